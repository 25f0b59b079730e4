#include "json_fields.h"

#include <cmath>
#include <sstream>

#include "evtraj/core/util/error.h"
#include "evtraj/core/util/json.h"

namespace evtraj::scene::detail {

namespace {
using json = nlohmann::json;

// Line and column (1-based) of a byte offset.
std::string LineColumn(const std::string& text, size_t byte) {
  size_t line = 1, column = 1;
  for (size_t i = 0; i < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return ::evtraj::detail::Concat("line ", line, ", column ", column, " (byte ", byte, ")");
}

std::string TypeName(const json& value) {
  if (value.is_number_integer()) return "integer";
  if (value.is_number_float()) return "number";
  return value.type_name();
}

std::string Number(double x) {
  std::ostringstream out;
  out.precision(17);
  out << x;
  return out.str();
}
}  // namespace

json ParseJsonText(const std::string& text, const std::string& source) {
  try {
    return ParseJsonRejectingDuplicates(text, source);
  } catch (const json::parse_error& e) {
    // nlohmann reports the byte just past the offending token.
    const size_t byte = e.byte > 0 ? e.byte - 1 : 0;
    Fail(source, ": malformed JSON at ", LineColumn(text, byte), ": ", e.what());
  } catch (const json::out_of_range& e) {
    // A literal such as 1e400 overflows a double: report it as a non-finite value.
    Fail(source, ": non-finite number in JSON (", e.what(), "); expected finite numbers");
  }
}

std::string Describe(const json& value) {
  std::string text = value.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text + " (" + TypeName(value) + ")";
}

std::string Interval::ToString() const {
  const bool lo_inf = std::isinf(lo), hi_inf = std::isinf(hi);
  if (lo_inf && hi_inf) return "a finite number";
  if (hi_inf) return std::string("a number ") + (lo_open ? "> " : ">= ") + Number(lo);
  if (lo_inf) return std::string("a number ") + (hi_open ? "< " : "<= ") + Number(hi);
  return std::string("a number in ") + (lo_open ? "(" : "[") + Number(lo) + ", " + Number(hi) +
         (hi_open ? ")" : "]");
}

Fields::Fields(const json& value, std::string path, const std::string& source)
    : value_(&value), path_(std::move(path)), source_(&source) {
  if (!value.is_object()) Bad(path_.empty() ? "/" : path_, value, "an object");
}

void Fields::Bad(const std::string& path, const json& value, const std::string& expected) const {
  Fail(*source_, ": ", path, ": found ", Describe(value), ", expected ", expected);
}

const json& Fields::Get(const std::string& key, json::value_t type, const std::string& expected) {
  used_.insert(key);
  const auto it = value_->find(key);
  EVTRAJ_CHECK(it != value_->end(), *source_, ": ", path_.empty() ? "/" : path_, ": missing key '",
               key, "', expected ", expected);
  const json& v = *it;
  bool ok = false;
  switch (type) {
    case json::value_t::number_float:
      ok = v.is_number();
      break;
    case json::value_t::number_integer:
      ok = v.is_number_integer();
      break;
    case json::value_t::number_unsigned:
      ok = v.is_number_unsigned();
      break;
    default:
      ok = v.type() == type;
  }
  if (!ok) Bad(PathOf(key), v, expected);
  return v;
}

double Fields::Number(const std::string& key, Interval range, const std::string& what) {
  const std::string expected = range.ToString() + " (" + what + ")";
  const json& v = Get(key, json::value_t::number_float, expected);
  const double x = v.get<double>();
  if (!std::isfinite(x) || !range.Contains(x)) Bad(PathOf(key), v, expected);
  return x;
}

int64_t Fields::Integer(const std::string& key, int64_t lo, int64_t hi, const std::string& what) {
  const std::string expected =
      ::evtraj::detail::Concat("an integer in [", lo, ", ", hi, "] (", what, ")");
  const json& v = Get(key, json::value_t::number_integer, expected);
  if (v.is_number_unsigned() && v.get<uint64_t>() > static_cast<uint64_t>(hi))
    Bad(PathOf(key), v, expected);
  const int64_t x = v.get<int64_t>();
  if (x < lo || x > hi) Bad(PathOf(key), v, expected);
  return x;
}

uint64_t Fields::Unsigned(const std::string& key, const std::string& what) {
  const json& v = Get(key, json::value_t::number_unsigned, "a non-negative integer (" + what + ")");
  return v.get<uint64_t>();
}

std::string Fields::String(const std::string& key, const std::string& what) {
  return Get(key, json::value_t::string, "a string (" + what + ")").get<std::string>();
}

bool Fields::Bool(const std::string& key, const std::string& what) {
  return Get(key, json::value_t::boolean, "true or false (" + what + ")").get<bool>();
}

std::vector<double> Fields::Numbers(const std::string& key, size_t count, Interval range,
                                    const std::string& what) {
  const std::string expected = ::evtraj::detail::Concat("an array of ", count, " numbers, each ",
                                                        range.ToString(), " (", what, ")");
  const json& v = Get(key, json::value_t::array, expected);
  if (v.size() != count) Bad(PathOf(key), v, expected);
  std::vector<double> out(count);
  for (size_t i = 0; i < count; ++i) {
    const std::string element_path = ::evtraj::detail::Concat(PathOf(key), "/", i);
    if (!v[i].is_number()) Bad(element_path, v[i], range.ToString() + " (" + what + ")");
    out[i] = v[i].get<double>();
    if (!std::isfinite(out[i]) || !range.Contains(out[i]))
      Bad(element_path, v[i], range.ToString() + " (" + what + ")");
  }
  return out;
}

std::vector<double> Fields::NumberArray(const std::string& key, size_t max_count, Interval range,
                                        const std::string& what) {
  const std::string element = range.ToString() + " (" + what + ")";
  const std::string expected =
      ::evtraj::detail::Concat("an array of at most ", max_count, " numbers, each ", element);
  const json& v = Get(key, json::value_t::array, expected);
  if (v.size() > max_count) Bad(PathOf(key), v, expected);
  std::vector<double> out;
  for (size_t i = 0; i < v.size(); ++i) {
    const std::string element_path = ::evtraj::detail::Concat(PathOf(key), "/", i);
    if (!v[i].is_number()) Bad(element_path, v[i], element);
    const double x = v[i].get<double>();
    if (!std::isfinite(x) || !range.Contains(x)) Bad(element_path, v[i], element);
    out.push_back(x);
  }
  return out;
}

Eigen::Vector3d Fields::Vector3(const std::string& key, Interval range, const std::string& what) {
  const auto v = Numbers(key, 3, range, what);
  return {v[0], v[1], v[2]};
}

std::vector<int64_t> Fields::IntegerArray(const std::string& key, int64_t lo, int64_t hi,
                                          const std::string& what) {
  const std::string element =
      ::evtraj::detail::Concat("an integer in [", lo, ", ", hi, "] (", what, ")");
  const json& v = Get(key, json::value_t::array, "an array of integers (" + what + ")");
  std::vector<int64_t> out;
  for (size_t i = 0; i < v.size(); ++i) {
    const std::string element_path = ::evtraj::detail::Concat(PathOf(key), "/", i);
    if (!v[i].is_number_integer()) Bad(element_path, v[i], element);
    const int64_t x = v[i].get<int64_t>();
    if (x < lo || x > hi) Bad(element_path, v[i], element);
    out.push_back(x);
  }
  return out;
}

Fields Fields::Object(const std::string& key) {
  return Fields(Get(key, json::value_t::object, "an object"), PathOf(key), *source_);
}

std::vector<Fields> Fields::Objects(const std::string& key, size_t min_size) {
  const std::string expected =
      ::evtraj::detail::Concat("an array of at least ", min_size, " objects");
  const json& v = Get(key, json::value_t::array, expected);
  if (v.size() < min_size) Bad(PathOf(key), v, expected);
  std::vector<Fields> out;
  for (size_t i = 0; i < v.size(); ++i)
    out.emplace_back(v[i], ::evtraj::detail::Concat(PathOf(key), "/", i), *source_);
  return out;
}

void Fields::Finish() const {
  for (auto it = value_->begin(); it != value_->end(); ++it) {
    if (used_.count(it.key())) continue;
    std::string known;
    for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
    Fail(*source_, ": ", PathOf(it.key()), ": unknown key '", it.key(),
         "', expected one of: ", known);
  }
}

}  // namespace evtraj::scene::detail
