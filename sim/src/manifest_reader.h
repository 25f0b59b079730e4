// Reading a simulate manifest without holding its entries: a dataset of 10^6 trajectories has
// a manifest of ~300 MB, whose DOM would take GBs. One streaming pass checks the JSON (no
// duplicate keys) and spools the entries of "trajectories", one compact JSON line each, to a
// scratch file; Next() then hands them back one at a time, in file order.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace evtraj::sim::detail {

class ManifestReader {
 public:
  // Reads `manifest`, spooling its entries to `scratch` (removed by the destructor). Throws
  // evtraj::Error naming the file and the byte offset for malformed JSON or a duplicate key.
  ManifestReader(const std::filesystem::path& manifest, std::filesystem::path scratch);
  ~ManifestReader();
  ManifestReader(const ManifestReader&) = delete;
  ManifestReader& operator=(const ManifestReader&) = delete;

  // The root value with "trajectories" emptied (format, scene hash, seed, ...).
  const nlohmann::json& header() const { return header_; }
  // Entries of "trajectories" (0 when the root is not an object or has none).
  int64_t entries() const { return entries_; }
  // The next entry and its JSON path (/trajectories/<k>); false after the last.
  bool Next(nlohmann::json* entry, std::string* path);

 private:
  std::filesystem::path scratch_;
  nlohmann::json header_;
  int64_t entries_ = 0;
  int64_t read_ = 0;
  std::ifstream spool_;
};

}  // namespace evtraj::sim::detail
