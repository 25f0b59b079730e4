#include "evtraj/study/recorded_lists.h"

#include <algorithm>
#include <fstream>

#include "evtraj/core/util/error.h"

namespace evtraj::study {

namespace fs = std::filesystem;

std::vector<int32_t> ListedThrows(const fs::path& list, const std::vector<std::string>& names) {
  std::ifstream in(list);
  EVTRAJ_CHECK(in, list.string(), ": cannot read the list of recorded throws");
  std::vector<int32_t> out;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    const size_t b = line.find_first_not_of(" \t\r"), e = line.find_last_not_of(" \t\r");
    if (b == std::string::npos) continue;
    const std::string stem = fs::path(line.substr(b, e - b + 1)).stem().string();
    const auto it = std::find(names.begin(), names.end(), stem);
    EVTRAJ_CHECK(it != names.end(), list.string(), ":", number, ": '", stem,
                 "' is not one of the recorded trajectories");
    out.push_back(static_cast<int32_t>(it - names.begin()));
  }
  EVTRAJ_CHECK(!out.empty(), list.string(), ": no trajectory listed");
  return out;
}

std::vector<int32_t> FoldOfThrows(const std::vector<fs::path>& lists,
                                  const std::vector<std::string>& names) {
  std::vector<int32_t> fold(names.size(), -1);
  for (size_t k = 0; k < lists.size(); ++k) {
    for (int32_t i : ListedThrows(lists[k], names)) {
      const auto at = static_cast<size_t>(i);
      EVTRAJ_CHECK(fold[at] < 0 || fold[at] == int32_t(k), lists[k].string(), ": '", names[at],
                   "' is already in the fold of ", lists[static_cast<size_t>(fold[at])].string(),
                   "; expected each recorded throw in one fold list");
      fold[at] = static_cast<int32_t>(k);
    }
  }
  for (size_t i = 0; i < fold.size(); ++i)
    EVTRAJ_CHECK(fold[i] >= 0, "recorded throw '", names[i], "' is in none of the ", lists.size(),
                 " fold lists (", lists.front().string(), ", ...); expected each in one");
  return fold;
}

}  // namespace evtraj::study
