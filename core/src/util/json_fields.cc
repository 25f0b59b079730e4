#include "evtraj/core/util/json_fields.h"

#include <cmath>
#include <sstream>

#include "evtraj/core/util/error.h"
#include "evtraj/core/util/json.h"

namespace evtraj {

namespace {
using json = nlohmann::json;
using detail::Concat;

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
  return Concat("line ", line, ", column ", column, " (byte ", byte, ")");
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

std::string IntegerRange(int64_t lo, int64_t hi) {
  return Concat("an integer in [", lo, ", ", hi, "]");
}
}  // namespace

json ParseJsonText(const std::string& text, const std::string& source) {
  try {
    return ParseJsonRejectingDuplicates(text, source);
  } catch (const json::parse_error& e) {
    // nlohmann reports the byte just past the offending token.
    const size_t byte = e.byte > 0 ? e.byte - 1 : 0;
    Fail(source, ": not valid JSON: malformed JSON at ", LineColumn(text, byte), ": ", e.what());
  } catch (const json::out_of_range& e) {
    // A literal such as 1e400 overflows a double: report it as a non-finite value.
    Fail(source, ": non-finite number in JSON (", e.what(), "); expected finite numbers");
  }
}

std::string DescribeJson(const json& value) {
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

JsonFields::JsonFields(const json& value, std::string path, const std::string& source)
    : value_(&value), path_(std::move(path)), source_(&source) {
  if (!value.is_object()) Bad(path_.empty() ? "/" : path_, value, "an object");
}

void JsonFields::Bad(const std::string& path, const json& value,
                     const std::string& expected) const {
  Fail(*source_, ": ", path, ": found ", DescribeJson(value), ", expected ", expected);
}

void JsonFields::BadMessage(const std::string& path, const std::string& message) const {
  Fail(*source_, ": ", path, ": ", message);
}

const json* JsonFields::Get(const std::string& key) {
  used_.insert(key);
  const auto it = value_->find(key);
  return it == value_->end() ? nullptr : &*it;
}

bool JsonFields::Has(const std::string& key) { return Get(key) != nullptr; }

const json& JsonFields::Require(const std::string& key, const std::string& expected) {
  const json* found = Get(key);
  EVTRAJ_CHECK(found != nullptr, *source_, ": ", PathOf(key), ": missing key '", key,
               "', expected ", expected);
  return *found;
}

const json& JsonFields::Require(const std::string& key, json::value_t type,
                                const std::string& expected) {
  const json& v = Require(key, expected);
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

int64_t JsonFields::CheckInteger(const json& v, const std::string& path, int64_t lo, int64_t hi,
                                 const std::string& expected) const {
  if (!v.is_number_integer()) Bad(path, v, expected);
  if (v.is_number_unsigned() && v.get<uint64_t>() > static_cast<uint64_t>(hi)) {
    Bad(path, v, expected);
  }
  const int64_t x = v.get<int64_t>();
  if (x < lo || x > hi) Bad(path, v, expected);
  return x;
}

double JsonFields::CheckNumber(const json& v, const std::string& path, Interval range,
                               const std::string& expected) const {
  if (!v.is_number()) Bad(path, v, expected);
  const double x = v.get<double>();
  if (!std::isfinite(x) || !range.Contains(x)) Bad(path, v, expected);
  return x;
}

double JsonFields::Number(const std::string& key, Interval range, const std::string& what) {
  const std::string expected = range.ToString() + " (" + what + ")";
  return CheckNumber(Require(key, json::value_t::number_float, expected), PathOf(key), range,
                     expected);
}

int64_t JsonFields::Integer(const std::string& key, int64_t lo, int64_t hi,
                            const std::string& what) {
  const std::string expected = IntegerRange(lo, hi) + " (" + what + ")";
  return CheckInteger(Require(key, json::value_t::number_integer, expected), PathOf(key), lo, hi,
                      expected);
}

uint64_t JsonFields::Unsigned(const std::string& key, const std::string& what) {
  return Require(key, json::value_t::number_unsigned, "a non-negative integer (" + what + ")")
      .get<uint64_t>();
}

std::string JsonFields::String(const std::string& key, const std::string& what) {
  return Require(key, json::value_t::string, "a string (" + what + ")").get<std::string>();
}

bool JsonFields::Bool(const std::string& key, const std::string& what) {
  return Require(key, json::value_t::boolean, "true or false (" + what + ")").get<bool>();
}

std::vector<double> JsonFields::Numbers(const std::string& key, size_t count, Interval range,
                                        const std::string& what) {
  const std::string element = range.ToString() + " (" + what + ")";
  const std::string expected = Concat("an array of ", count, " numbers, each ", element);
  const json& v = Require(key, json::value_t::array, expected);
  if (v.size() != count) Bad(PathOf(key), v, expected);
  std::vector<double> out(count);
  for (size_t i = 0; i < count; ++i)
    out[i] = CheckNumber(v[i], Concat(PathOf(key), "/", i), range, element);
  return out;
}

std::vector<double> JsonFields::NumberArray(const std::string& key, size_t max_count,
                                            Interval range, const std::string& what) {
  const std::string element = range.ToString() + " (" + what + ")";
  const std::string expected =
      Concat("an array of at most ", max_count, " numbers, each ", element);
  const json& v = Require(key, json::value_t::array, expected);
  if (v.size() > max_count) Bad(PathOf(key), v, expected);
  std::vector<double> out;
  for (size_t i = 0; i < v.size(); ++i)
    out.push_back(CheckNumber(v[i], Concat(PathOf(key), "/", i), range, element));
  return out;
}

std::vector<int64_t> JsonFields::IntegerArray(const std::string& key, int64_t lo, int64_t hi,
                                              const std::string& what) {
  const std::string element = IntegerRange(lo, hi) + " (" + what + ")";
  const json& v = Require(key, json::value_t::array, "an array of integers (" + what + ")");
  std::vector<int64_t> out;
  for (size_t i = 0; i < v.size(); ++i)
    out.push_back(CheckInteger(v[i], Concat(PathOf(key), "/", i), lo, hi, element));
  return out;
}

JsonFields JsonFields::Object(const std::string& key) {
  return JsonFields(Require(key, json::value_t::object, "an object"), PathOf(key), *source_);
}

std::vector<JsonFields> JsonFields::Objects(const std::string& key, size_t min_size) {
  const std::string expected = Concat("an array of at least ", min_size, " objects");
  const json& v = Require(key, json::value_t::array, expected);
  if (v.size() < min_size) Bad(PathOf(key), v, expected);
  std::vector<JsonFields> out;
  for (size_t i = 0; i < v.size(); ++i)
    out.emplace_back(v[i], Concat(PathOf(key), "/", i), *source_);
  return out;
}

void JsonFields::Int(const std::string& key, int lo, int hi, int* out) {
  if (const json* v = Get(key))
    *out = static_cast<int>(CheckInteger(*v, PathOf(key), lo, hi, IntegerRange(lo, hi)));
}

void JsonFields::Seed(const std::string& key, uint64_t* out) {
  if (const json* v = Get(key)) {
    if (!v->is_number_unsigned()) Bad(PathOf(key), *v, "a non-negative integer seed");
    *out = v->get<uint64_t>();
  }
}

void JsonFields::Number(const std::string& key, Interval range, double* out) {
  if (const json* v = Get(key)) *out = CheckNumber(*v, PathOf(key), range, range.ToString());
}

void JsonFields::Bool(const std::string& key, bool* out) {
  if (const json* v = Get(key)) {
    if (!v->is_boolean()) Bad(PathOf(key), *v, "true or false");
    *out = v->get<bool>();
  }
}

void JsonFields::String(const std::string& key, const std::set<std::string>& allowed,
                        std::string* out) {
  const json* v = Get(key);
  if (v == nullptr) return;
  std::string expected = "a non-empty string";
  if (!allowed.empty()) {
    expected = "one of";
    for (const auto& a : allowed) expected += " \"" + a + "\"";
  }
  if (!v->is_string() || v->get<std::string>().empty() ||
      (!allowed.empty() && !allowed.contains(v->get<std::string>()))) {
    Bad(PathOf(key), *v, expected);
  }
  *out = v->get<std::string>();
}

void JsonFields::Ints(const std::string& key, int lo, int hi, std::vector<int>* out) {
  const json* v = Get(key);
  if (v == nullptr) return;
  if (!v->is_array()) Bad(PathOf(key), *v, "an array of integers");
  std::vector<int> values;
  for (size_t i = 0; i < v->size(); ++i) {
    values.push_back(static_cast<int>(
        CheckInteger((*v)[i], Concat(PathOf(key), "/", i), lo, hi, IntegerRange(lo, hi))));
  }
  if (std::set<int>(values.begin(), values.end()).size() != values.size())
    BadMessage(PathOf(key), "values must be distinct");
  *out = std::move(values);
}

void JsonFields::Numbers(const std::string& key, Interval range, std::vector<double>* out) {
  const json* v = Get(key);
  if (v == nullptr) return;
  if (!v->is_array()) Bad(PathOf(key), *v, "an array of numbers");
  std::vector<double> values;
  for (size_t i = 0; i < v->size(); ++i)
    values.push_back(CheckNumber((*v)[i], Concat(PathOf(key), "/", i), range, range.ToString()));
  if (std::set<double>(values.begin(), values.end()).size() != values.size())
    BadMessage(PathOf(key), "values must be distinct");
  *out = std::move(values);
}

JsonFields JsonFields::ObjectOrEmpty(const std::string& key) {
  static const json kEmpty = json::object();
  const json* v = Get(key);
  return JsonFields(v ? *v : kEmpty, PathOf(key), *source_);
}

void JsonFields::Finish() const {
  for (auto it = value_->begin(); it != value_->end(); ++it) {
    if (used_.count(it.key())) continue;
    std::string known;
    for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
    Fail(*source_, ": ", PathOf(it.key()), ": unknown key '", it.key(),
         "', expected one of: ", known);
  }
}

}  // namespace evtraj
