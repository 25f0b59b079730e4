// Lists of recorded throws by file name (holdout lists, fold lists, compare --only), read into
// indices of the recorded folder's sorted files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace evtraj::study {

// The recorded throws named in `list` (file names, one a line, '#' comments), as indices into
// `names` (the recorded files' stems, sorted: the ids of results' per_throw). Errors name the
// list, the line and the name.
std::vector<int32_t> ListedThrows(const std::filesystem::path& list,
                                  const std::vector<std::string>& names);

// Throw i's fold (an index into `lists`) from fold lists of recorded file names (ListedThrows);
// an error names the list when a throw is in two of them or the throw when it is in none.
std::vector<int32_t> FoldOfThrows(const std::vector<std::filesystem::path>& lists,
                                  const std::vector<std::string>& names);

}  // namespace evtraj::study
