#include "evtraj/core/track/recorded.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string_view>

#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"

namespace evtraj {

Track ReadRecordedTrajectory(const std::filesystem::path& path,
                             std::vector<std::array<double, 3>>* peer) {
  if (peer) peer->clear();
  const std::string text = ReadFile(path);
  const std::string source = path.string();
  Track track;
  double t_s = 0;
  size_t line_no = 0;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + start, end - start);
    start = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.find_first_not_of(" \t") == std::string_view::npos) continue;
    // six comma-separated numbers with optional blanks around them
    double values[6];
    size_t count = 0;
    size_t pos = 0;
    while (true) {
      size_t comma = line.find(',', pos);
      std::string_view cell =
          line.substr(pos, comma == std::string_view::npos ? line.npos : comma - pos);
      while (!cell.empty() && (cell.front() == ' ' || cell.front() == '\t')) cell.remove_prefix(1);
      while (!cell.empty() && (cell.back() == ' ' || cell.back() == '\t')) cell.remove_suffix(1);
      EVTRAJ_CHECK(count < 6, source, ":", line_no,
                   ": more than 6 values; expected 'dt , x , y , c4 , c5 , c6'");
      double value = 0;
      auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
      EVTRAJ_CHECK(!cell.empty() && ec == std::errc() && ptr == cell.data() + cell.size() &&
                       std::isfinite(value),
                   source, ":", line_no, ": value ", count + 1, " '", std::string(cell),
                   "': expected a finite number (line format 'dt , x , y , c4 , c5 , c6')");
      values[count++] = value;
      if (comma == std::string_view::npos) break;
      pos = comma + 1;
    }
    EVTRAJ_CHECK(count == 6, source, ":", line_no, ": ", count,
                 " values; expected 6 ('dt , x , y , c4 , c5 , c6')");
    EVTRAJ_CHECK(values[0] >= 0, source, ":", line_no, ": dt = ", values[0],
                 " s; expected a non-negative time since the previous line");
    t_s += values[0];
    track.push_back({static_cast<int64_t>(std::llround(t_s * 1e6)), values[1], values[2]});
    if (peer) peer->push_back({values[3], values[4], values[5]});
  }
  EVTRAJ_CHECK(!track.empty(), source, ": no data lines; expected 'dt , x , y , c4 , c5 , c6'");
  return track;
}

std::vector<Track> ReadRecordedTrajectories(const std::filesystem::path& dir,
                                            std::vector<std::string>* names,
                                            std::vector<std::vector<std::array<double, 3>>>* peer) {
  EVTRAJ_CHECK(std::filesystem::is_directory(dir), dir.string(),
               ": not a directory; expected the folder of recorded *.txt trajectories");
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().extension() == ".txt")
      files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  EVTRAJ_CHECK(!files.empty(), dir.string(), ": no *.txt trajectory files");
  std::vector<Track> tracks;
  tracks.reserve(files.size());
  for (const auto& f : files) {
    tracks.push_back(ReadRecordedTrajectory(f, peer ? &peer->emplace_back() : nullptr));
    if (names) names->push_back(f.stem().string());
  }
  return tracks;
}

}  // namespace evtraj
