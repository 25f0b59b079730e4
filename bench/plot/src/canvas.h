// Drawing primitives shared by the line plot and the trajectory plot (private to evtraj_plot):
// panels with ticked axes, text, markers, dashed lines, legends, PNG encoding.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "evtraj/plot/line_plot.h"
#include "evtraj/plot/ticks.h"

namespace evtraj::plot::detail {

inline cv::Scalar ToScalar(Rgb c) { return cv::Scalar(c.b, c.g, c.r); }

// Horizontal anchor of a text: org.x is its left edge, centre or right edge.
enum class Align { kLeft, kCentre, kRight };

// Text with its vertical centre at org.y.
void DrawText(cv::Mat& img, const std::string& text, cv::Point org, double scale, cv::Scalar color,
              Align align = Align::kLeft, int thickness = 1);
// Text rotated 90° counter-clockwise (reading upwards), centred on `centre`.
void DrawVerticalText(cv::Mat& img, const std::string& text, cv::Point centre, double scale,
                      cv::Scalar color);

// Fractional-pixel drawing (cv::LINE_AA with a 4-bit shift).
void DrawLine(cv::Mat& img, cv::Point2d a, cv::Point2d b, cv::Scalar color, int width_px);
void DrawPolyline(cv::Mat& img, const std::vector<cv::Point2d>& points, cv::Scalar color,
                  int width_px);
// Dashes of `dash_px` separated by gaps of `gap_px`, continued across vertices.
void DrawDashedPolyline(cv::Mat& img, const std::vector<cv::Point2d>& points, cv::Scalar color,
                        int width_px, double dash_px = 8, double gap_px = 5);
void DrawMarker(cv::Mat& img, cv::Point2d p, Marker marker, int radius_px, cv::Scalar color);

// One axis of a panel: its range, ticks and scale.
struct AxisScale {
  AxisTicks ticks;
  bool log = false;
  // Image y grows downwards; `reversed` puts lo at the top of a vertical axis (image rows).
  bool reversed = false;
  // Position of v along the axis in [0, 1] (outside for data beyond the range).
  double Unit(double v) const;
};

// The range of an axis from its data values (already validated), honouring fixed limits.
AxisScale MakeScale(const Axis& axis, double data_lo, double data_hi, int target_ticks);

// A rectangle of the image holding one set of axes.
class Panel {
 public:
  // `outer` is the panel's share of the image; the plot area is inset for labels and title.
  Panel(cv::Rect outer, AxisScale x, AxisScale y, double font_scale);

  const cv::Rect& area() const { return area_; }
  cv::Point2d ToPixel(double x, double y) const;
  // The plot area as a sub-image: drawing into it clips to the axes.
  cv::Mat Clip(cv::Mat& img) const { return img(area_); }
  // ToPixel relative to the clip sub-image.
  cv::Point2d ToClip(double x, double y) const;

  // Background, grid, frame, ticks and tick labels, axis labels and the title.
  void DrawAxes(cv::Mat& img, const std::string& title, const std::string& x_label,
                const std::string& y_label) const;

 private:
  cv::Rect outer_;
  cv::Rect area_;
  AxisScale x_;
  AxisScale y_;
  double font_scale_;
};

struct LegendEntry {
  std::string name;
  cv::Scalar color;
  bool line = true;
  bool dashed = false;
  Marker marker = Marker::kNone;
};

// A framed legend in a corner of `area`. kBest picks the corner whose box covers the fewest of
// `points` (ties in the order top right, top left, bottom right, bottom left).
void DrawLegend(cv::Mat& img, const cv::Rect& area, const std::vector<LegendEntry>& entries,
                LegendPosition position, const std::vector<cv::Point2d>& points, double font_scale);

// PNG bytes of a BGR image; throws evtraj::Error if encoding fails.
std::string EncodePng(const cv::Mat& img);

}  // namespace evtraj::plot::detail
