#include "evtraj/core/track/track.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"

namespace evtraj {

size_t CsvTable::Column(const std::string& name, const std::string& source) const {
  auto it = std::find(columns.begin(), columns.end(), name);
  EVTRAJ_CHECK(it != columns.end(), source, ": missing column '", name, "'");
  return static_cast<size_t>(it - columns.begin());
}

TrackPoint InterpolateBetween(const TrackPoint& a, const TrackPoint& b, int64_t t_us) {
  const int64_t span = b.t_us - a.t_us;
  const double w = span != 0 ? static_cast<double>(t_us - a.t_us) / static_cast<double>(span) : 0.0;
  return {t_us, a.u_px + w * (b.u_px - a.u_px), a.v_px + w * (b.v_px - a.v_px)};
}

std::vector<Track> SplitAtGaps(const Track& track, int64_t max_gap_us) {
  std::vector<Track> stretches;
  for (size_t i = 0; i < track.size(); ++i) {
    if (i == 0 || (max_gap_us > 0 && track[i].t_us - track[i - 1].t_us > max_gap_us))
      stretches.emplace_back();
    stretches.back().push_back(track[i]);
  }
  return stretches;
}

Track JoinStretches(const std::vector<Track>& stretches) {
  Track out;
  for (const Track& s : stretches) out.insert(out.end(), s.begin(), s.end());
  return out;
}

std::optional<TrackPoint> InterpolateTrack(const Track& track, int64_t t_us) {
  if (track.empty() || t_us < track.front().t_us || t_us > track.back().t_us) return std::nullopt;
  // the first point at or after t_us; exists, as t_us <= back().t_us
  const auto after = std::lower_bound(track.begin(), track.end(), t_us,
                                      [](const TrackPoint& p, int64_t t) { return p.t_us < t; });
  if (after->t_us == t_us) return *after;
  return InterpolateBetween(*(after - 1), *after, t_us);
}

bool CsvTable::HasColumn(const std::string& name) const {
  return std::find(columns.begin(), columns.end(), name) != columns.end();
}

namespace {
std::vector<std::string_view> SplitComma(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  while (true) {
    size_t comma = line.find(',', start);
    std::string_view cell =
        line.substr(start, comma == std::string_view::npos ? line.npos : comma - start);
    while (!cell.empty() && (cell.front() == ' ' || cell.front() == '\t')) cell.remove_prefix(1);
    while (!cell.empty() && (cell.back() == ' ' || cell.back() == '\t' || cell.back() == '\r'))
      cell.remove_suffix(1);
    out.push_back(cell);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}
}  // namespace

CsvTable ParseCsv(const std::string& text, const std::string& source) {
  CsvTable table;
  std::istringstream in(text);
  std::string line;
  size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r") continue;
    auto cells = SplitComma(line);
    if (table.columns.empty()) {
      for (auto c : cells) table.columns.emplace_back(c);
      continue;
    }
    EVTRAJ_CHECK(cells.size() == table.columns.size(), source, ":", line_no, ": expected ",
                 table.columns.size(), " comma-separated values, found ", cells.size());
    std::vector<double> row(cells.size());
    for (size_t i = 0; i < cells.size(); ++i) {
      const auto cell = cells[i];
      auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), row[i]);
      EVTRAJ_CHECK(ec == std::errc() && ptr == cell.data() + cell.size() && !cell.empty() &&
                       std::isfinite(row[i]),
                   source, ":", line_no, ": column '", table.columns[i],
                   "': expected a finite number, found '", std::string(cell), "'");
    }
    table.rows.push_back(std::move(row));
  }
  EVTRAJ_CHECK(!table.columns.empty(), source, ": empty file, expected a CSV header line");
  return table;
}

CsvTable ReadCsv(const std::filesystem::path& path) {
  return ParseCsv(ReadFile(path), path.string());
}

Track ReadTrack(const std::filesystem::path& path, int ball, bool in_view_only) {
  const CsvTable table = ReadCsv(path);
  const std::string source = path.string();
  const size_t t = table.Column("t_us", source);
  const size_t u = table.Column("u_px", source);
  const size_t v = table.Column("v_px", source);
  const bool has_ball = table.HasColumn("ball");
  const size_t b = has_ball ? table.Column("ball") : 0;
  const bool has_view = table.HasColumn("in_view");
  const size_t iv = has_view ? table.Column("in_view") : 0;
  Track track;
  track.reserve(table.rows.size());
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const auto& row = table.rows[r];
    if (has_ball && static_cast<int>(row[b]) != ball) continue;
    if (in_view_only && has_view && row[iv] == 0) continue;
    const auto t_us = static_cast<int64_t>(std::llround(row[t]));
    EVTRAJ_CHECK(track.empty() || t_us >= track.back().t_us, source, ": data row ", r + 1,
                 ": t_us=", t_us, " is earlier than the previous row's ", track.back().t_us,
                 "; expected non-decreasing timestamps");
    track.push_back({t_us, row[u], row[v]});
  }
  return track;
}

void WriteTrack(const std::filesystem::path& path, const Track& track) {
  std::string out = "t_us,u_px,v_px\n";
  out.reserve(out.size() + track.size() * 32);
  char buf[96];
  for (const auto& p : track) {
    const int n = std::snprintf(buf, sizeof buf, "%lld,%.4f,%.4f\n", static_cast<long long>(p.t_us),
                                p.u_px, p.v_px);
    out.append(buf, static_cast<size_t>(n));
  }
  WriteFileAtomic(path, out);
}

}  // namespace evtraj
