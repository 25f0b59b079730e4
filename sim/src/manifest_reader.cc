#include "manifest_reader.h"

#include <set>
#include <vector>

#include "evtraj/core/util/error.h"

namespace evtraj::sim::detail {

namespace fs = std::filesystem;
using json = nlohmann::json;

ManifestReader::ManifestReader(const fs::path& manifest, fs::path scratch)
    : scratch_(std::move(scratch)) {
  const std::string source = manifest.string();
  std::ifstream in(manifest, std::ios::binary);
  EVTRAJ_CHECK(in.is_open(), source, ": cannot open the manifest");
  std::ofstream spool(scratch_, std::ios::binary | std::ios::trunc);
  EVTRAJ_CHECK(spool.is_open(), scratch_.string(), ": cannot open a scratch file for writing");

  // nlohmann's parser callback sees every value as it closes: an entry of /trajectories (an
  // object at depth 2 under the root's "trajectories") is written out and dropped from the DOM
  std::vector<std::set<std::string>> keys;  // keys of each open object, for duplicates
  std::string top_key;
  std::string duplicate;
  auto callback = [&](int depth, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        keys.emplace_back();
        return true;
      case json::parse_event_t::key: {
        const std::string k = parsed.get<std::string>();
        if (!keys.back().insert(k).second && duplicate.empty()) duplicate = k;
        if (depth == 1) top_key = k;
        return true;
      }
      case json::parse_event_t::object_end:
        keys.pop_back();
        if (depth == 2 && top_key == "trajectories") {
          spool << parsed.dump() << '\n';
          ++entries_;
          return false;
        }
        return true;
      default:
        return true;
    }
  };
  try {
    header_ = json::parse(in, callback);
  } catch (const json::parse_error& e) {
    Fail(source, ": malformed JSON at byte ", e.byte > 0 ? e.byte - 1 : 0, ": ", e.what());
  } catch (const json::out_of_range& e) {
    Fail(source, ": non-finite number in JSON (", e.what(), "); expected finite numbers");
  }
  EVTRAJ_CHECK(duplicate.empty(), source, ": duplicate key \"", duplicate,
               "\"; expected each key once per object");
  spool.close();
  EVTRAJ_CHECK(spool.good(), scratch_.string(), ": write error (disk full?)");
  spool_.open(scratch_, std::ios::binary);
  EVTRAJ_CHECK(spool_.is_open(), scratch_.string(), ": cannot reopen the scratch file");
}

ManifestReader::~ManifestReader() {
  spool_.close();
  std::error_code ignored;
  fs::remove(scratch_, ignored);
}

bool ManifestReader::Next(json* entry, std::string* path) {
  std::string line;
  if (read_ >= entries_ || !std::getline(spool_, line)) return false;
  *entry = json::parse(line);
  *path = "/trajectories/" + std::to_string(read_++);
  return true;
}

}  // namespace evtraj::sim::detail
