// Strict reading of JSON objects for the scene loader and the dataset manifest: every access
// names the file and the JSON path, and Finish() rejects keys nobody asked for.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

namespace evtraj::scene::detail {

// Parses JSON text; malformed text and overflowing numbers are evtraj::Error with the line and
// column.
nlohmann::json ParseJsonText(const std::string& text, const std::string& source);

// Short rendering of a value for error messages, with its JSON type.
std::string Describe(const nlohmann::json& value);

// A closed or half-open numeric interval, printed in errors.
struct Interval {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;
  bool Contains(double x) const {
    return (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
  }
  std::string ToString() const;
};

inline Interval AtLeast(double lo) { return {lo, std::numeric_limits<double>::infinity()}; }
inline Interval Positive() { return {0, std::numeric_limits<double>::infinity(), true, false}; }
inline Interval Between(double lo, double hi) { return {lo, hi}; }
inline Interval AnyFinite() { return {}; }

// A view of one JSON object at `path` ("" for the root) of file `source`.
class Fields {
 public:
  Fields(const nlohmann::json& value, std::string path, const std::string& source);

  // Required members; `what` says what the value means (with its unit) in errors.
  double Number(const std::string& key, Interval range, const std::string& what);
  int64_t Integer(const std::string& key, int64_t lo, int64_t hi, const std::string& what);
  uint64_t Unsigned(const std::string& key, const std::string& what);
  std::string String(const std::string& key, const std::string& what);
  bool Bool(const std::string& key, const std::string& what);
  Eigen::Vector3d Vector3(const std::string& key, Interval range, const std::string& what);
  std::vector<double> Numbers(const std::string& key, size_t count, Interval range,
                              const std::string& what);
  // An array of at most `max_count` numbers (possibly empty), each finite and in `range`.
  std::vector<double> NumberArray(const std::string& key, size_t max_count, Interval range,
                                  const std::string& what);
  // An array of integers of any length, each in [lo, hi].
  std::vector<int64_t> IntegerArray(const std::string& key, int64_t lo, int64_t hi,
                                    const std::string& what);
  Fields Object(const std::string& key);
  // The elements of an array member (at least `min_size`), each an object.
  std::vector<Fields> Objects(const std::string& key, size_t min_size);

  // Whether an optional member is present (it then counts as a known key).
  bool Has(const std::string& key) {
    used_.insert(key);
    return value_->contains(key);
  }
  // Path of a member, for errors raised by callers (cross-field checks).
  std::string PathOf(const std::string& key) const { return path_ + "/" + key; }
  const std::string& path() const { return path_; }
  const std::string& source() const { return *source_; }

  // Fails on any member that was never asked for.
  void Finish() const;

 private:
  const nlohmann::json& Get(const std::string& key, nlohmann::json::value_t type,
                            const std::string& expected);
  [[noreturn]] void Bad(const std::string& path, const nlohmann::json& value,
                        const std::string& expected) const;

  const nlohmann::json* value_;
  std::string path_;
  const std::string* source_;
  std::set<std::string> used_;
};

}  // namespace evtraj::scene::detail
