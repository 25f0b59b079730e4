// Line and scatter plots written as PNG (OpenCV drawing, anti-aliased): nice ticks with labels,
// axis labels, title, legend, several series with colours and markers, optional error bars
// (mean ± std) and log axes. Used for the paper's Fig. 4 and Fig. 5.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace evtraj::plot {

// An sRGB colour.
struct Rgb {
  uint8_t r = 0;
  uint8_t g = 0;
  uint8_t b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

// Colour i of a ten-colour qualitative palette (matplotlib's tab10), cycling.
Rgb PaletteColor(size_t i);

enum class Marker { kNone, kCircle, kSquare, kTriangle, kDiamond, kCross };

// One data series. Points are drawn in the given order (a line joins consecutive points).
struct Series {
  // Legend entry; an empty name keeps the series out of the legend.
  std::string name;
  std::vector<double> x;
  std::vector<double> y;
  // Error bars y ± y_std (same length as y), or empty for none.
  std::vector<double> y_std;
  // Colour; unset = PaletteColor(index of the series).
  std::optional<Rgb> color;
  // Join points with a line (false: scatter plot).
  bool line = true;
  Marker marker = Marker::kCircle;
  // Line width and marker half-size in pixels at the plot's size.
  int line_width_px = 2;
  int marker_radius_px = 4;
};

struct Axis {
  std::string label;
  // Logarithmic scale (all values, error-bar ends included, must then be > 0).
  bool log = false;
  // The largest value at the origin end (a vertical axis grows downwards: image rows).
  bool reversed = false;
  // Fixed limits; unset = the data range with a small margin (linear axes start and end on a
  // tick). Data outside fixed limits is clipped.
  std::optional<double> min;
  std::optional<double> max;
};

enum class LegendPosition { kBest, kTopRight, kTopLeft, kBottomRight, kBottomLeft, kNone };

struct LinePlot {
  std::string title;
  Axis x_axis;
  Axis y_axis;
  std::vector<Series> series;
  // kBest: the corner covering the fewest data points.
  LegendPosition legend = LegendPosition::kBest;
  // Image size in pixels (200..8000).
  int width_px = 800;
  int height_px = 600;

  // Throws evtraj::Error saying what is wrong: mismatched lengths, non-finite values, values
  // <= 0 on a log axis, negative std, min >= max, size out of range, no data at all.
  void Validate() const;
};

// The plot as PNG bytes. Deterministic: the same plot gives the same bytes.
std::string RenderPng(const LinePlot& plot);

// Renders and writes the PNG atomically.
void WritePng(const std::filesystem::path& path, const LinePlot& plot);

}  // namespace evtraj::plot
