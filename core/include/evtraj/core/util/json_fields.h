// Strict reading of the JSON objects users write (scenes, bench configs, model files, manifests):
// every access names the file and the JSON path, values are checked against their range, and
// Finish() rejects keys nobody asked for (a typo is an error, not a silently ignored option).
#pragma once

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

namespace evtraj {

// Parses JSON text, duplicate keys rejected (util/json.h); malformed text and overflowing
// numbers are evtraj::Error naming `source` and the line and column.
nlohmann::json ParseJsonText(const std::string& text, const std::string& source);

// Short rendering of a value for error messages, with its JSON type: `"304" (string)`.
std::string DescribeJson(const nlohmann::json& value);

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

// A view of one JSON object at `path` ("" for the root) of file `source`. Errors are
// evtraj::Error: "SOURCE: PATH: found VALUE (type), expected WHAT". Not thread-safe (it records
// the keys read); the viewed JSON and `source` must outlive it.
class JsonFields {
 public:
  JsonFields(const nlohmann::json& value, std::string path, const std::string& source);

  // Required members; `what` says what the value means (with its unit) in errors.
  double Number(const std::string& key, Interval range, const std::string& what);
  int64_t Integer(const std::string& key, int64_t lo, int64_t hi, const std::string& what);
  uint64_t Unsigned(const std::string& key, const std::string& what);
  std::string String(const std::string& key, const std::string& what);
  bool Bool(const std::string& key, const std::string& what);
  std::vector<double> Numbers(const std::string& key, size_t count, Interval range,
                              const std::string& what);
  // An array of at most `max_count` numbers (possibly empty), each finite and in `range`.
  std::vector<double> NumberArray(const std::string& key, size_t max_count, Interval range,
                                  const std::string& what);
  // An array of integers of any length, each in [lo, hi].
  std::vector<int64_t> IntegerArray(const std::string& key, int64_t lo, int64_t hi,
                                    const std::string& what);
  // A required member, of JSON type `type` (any number for number_float).
  const nlohmann::json& Require(const std::string& key, nlohmann::json::value_t type,
                                const std::string& expected);
  // A required member of any type.
  const nlohmann::json& Require(const std::string& key, const std::string& expected);
  JsonFields Object(const std::string& key);
  // The elements of an array member (at least `min_size`), each an object.
  std::vector<JsonFields> Objects(const std::string& key, size_t min_size);

  // Optional members: `*out` is left as it is (the default) when the key is absent.
  void Int(const std::string& key, int lo, int hi, int* out);
  void Seed(const std::string& key, uint64_t* out);
  void Number(const std::string& key, Interval range, double* out);
  void Bool(const std::string& key, bool* out);
  // A non-empty string, one of `allowed` unless it is empty.
  void String(const std::string& key, const std::set<std::string>& allowed, std::string* out);
  // Arrays of distinct values.
  void Ints(const std::string& key, int lo, int hi, std::vector<int>* out);
  void Numbers(const std::string& key, Interval range, std::vector<double>* out);
  // A member object, or an empty one when absent.
  JsonFields ObjectOrEmpty(const std::string& key);
  // The member's value (nullptr when absent); the key counts as known.
  const nlohmann::json* Get(const std::string& key);

  // Whether an optional member is present (it then counts as a known key).
  bool Has(const std::string& key);
  // Path of a member, for errors raised by callers (cross-field checks).
  std::string PathOf(const std::string& key) const { return path_ + "/" + key; }
  const std::string& path() const { return path_; }
  const std::string& source() const { return *source_; }
  [[noreturn]] void Bad(const std::string& path, const nlohmann::json& value,
                        const std::string& expected) const;
  [[noreturn]] void BadMessage(const std::string& path, const std::string& message) const;

  // Fails on any member that was never asked for.
  void Finish() const;

 private:
  int64_t CheckInteger(const nlohmann::json& v, const std::string& path, int64_t lo, int64_t hi,
                       const std::string& expected) const;
  double CheckNumber(const nlohmann::json& v, const std::string& path, Interval range,
                     const std::string& expected) const;

  const nlohmann::json* value_;
  std::string path_;
  const std::string* source_;
  std::set<std::string> used_;
};

}  // namespace evtraj
