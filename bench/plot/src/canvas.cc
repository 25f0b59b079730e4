#include "canvas.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "evtraj/emulator/image_io.h"

namespace evtraj::plot::detail {

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
// Sub-pixel bits for OpenCV's fixed-point drawing.
constexpr int kShift = 4;
constexpr double kScale = 1 << kShift;

cv::Point Fixed(cv::Point2d p) {
  return {static_cast<int>(std::lround(p.x * kScale)), static_cast<int>(std::lround(p.y * kScale))};
}

const cv::Scalar kInk(40, 40, 40);
const cv::Scalar kGrid(232, 232, 232);
const cv::Scalar kFrame(120, 120, 120);

}  // namespace

void DrawText(cv::Mat& img, const std::string& text, cv::Point org, double scale, cv::Scalar color,
              Align align, int thickness) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, thickness, &baseline);
  int x = org.x;
  if (align == Align::kCentre) x -= size.width / 2;
  if (align == Align::kRight) x -= size.width;
  cv::putText(img, text, {x, org.y + size.height / 2}, kFont, scale, color, thickness, cv::LINE_AA);
}

void DrawVerticalText(cv::Mat& img, const std::string& text, cv::Point centre, double scale,
                      cv::Scalar color) {
  if (text.empty()) return;
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, 1, &baseline);
  // draw into a coverage mask, rotate it and blend the colour through it
  cv::Mat mask = cv::Mat::zeros(size.height + baseline + 4, size.width + 4, CV_8UC1);
  cv::putText(mask, text, {2, size.height + 2}, kFont, scale, cv::Scalar(255), 1, cv::LINE_AA);
  cv::Mat rotated;
  cv::rotate(mask, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  const cv::Rect target(centre.x - rotated.cols / 2, centre.y - rotated.rows / 2, rotated.cols,
                        rotated.rows);
  const cv::Rect clipped = target & cv::Rect(0, 0, img.cols, img.rows);
  for (int r = clipped.y; r < clipped.y + clipped.height; ++r) {
    for (int c = clipped.x; c < clipped.x + clipped.width; ++c) {
      const double a = rotated.at<uint8_t>(r - target.y, c - target.x) / 255.0;
      auto& px = img.at<cv::Vec3b>(r, c);
      for (int k = 0; k < 3; ++k) {
        px[k] = cv::saturate_cast<uint8_t>(px[k] * (1 - a) + color[k] * a);
      }
    }
  }
}

void DrawLine(cv::Mat& img, cv::Point2d a, cv::Point2d b, cv::Scalar color, int width_px) {
  cv::line(img, Fixed(a), Fixed(b), color, width_px, cv::LINE_AA, kShift);
}

void DrawPolyline(cv::Mat& img, const std::vector<cv::Point2d>& points, cv::Scalar color,
                  int width_px) {
  if (points.size() < 2) return;
  std::vector<cv::Point> fixed;
  fixed.reserve(points.size());
  for (const auto& p : points) fixed.push_back(Fixed(p));
  cv::polylines(img, fixed, false, color, width_px, cv::LINE_AA, kShift);
}

void DrawDashedPolyline(cv::Mat& img, const std::vector<cv::Point2d>& points, cv::Scalar color,
                        int width_px, double dash_px, double gap_px) {
  // phase runs along the whole path so dashes continue across short segments
  double phase = 0;
  const double period = dash_px + gap_px;
  for (size_t i = 1; i < points.size(); ++i) {
    const cv::Point2d a = points[i - 1];
    const cv::Point2d d = points[i] - a;
    const double length = std::hypot(d.x, d.y);
    double s = 0;
    while (s < length) {
      const double in_period = std::fmod(phase + s, period);
      const bool on = in_period < dash_px;
      const double run = std::min(length - s, on ? dash_px - in_period : period - in_period);
      if (on) DrawLine(img, a + d * (s / length), a + d * ((s + run) / length), color, width_px);
      s += run;
    }
    phase += length;
  }
}

void DrawMarker(cv::Mat& img, cv::Point2d p, Marker marker, int radius_px, cv::Scalar color) {
  const double r = radius_px;
  auto poly = [&](std::initializer_list<cv::Point2d> offsets) {
    std::vector<cv::Point> pts;
    for (const auto& o : offsets) pts.push_back(Fixed(p + o));
    cv::fillConvexPoly(img, pts, color, cv::LINE_AA, kShift);
  };
  switch (marker) {
    case Marker::kNone:
      break;
    case Marker::kCircle:
      cv::circle(img, Fixed(p), static_cast<int>(std::lround(r * kScale)), color, cv::FILLED,
                 cv::LINE_AA, kShift);
      break;
    case Marker::kSquare: {
      const double h = r * 0.85;
      poly({{-h, -h}, {h, -h}, {h, h}, {-h, h}});
      break;
    }
    case Marker::kTriangle:
      poly({{0, -r * 1.15}, {r, r * 0.75}, {-r, r * 0.75}});
      break;
    case Marker::kDiamond:
      poly({{0, -r * 1.2}, {r, 0}, {0, r * 1.2}, {-r, 0}});
      break;
    case Marker::kCross: {
      const int w = std::max(1, radius_px / 2);
      DrawLine(img, p + cv::Point2d(-r, -r), p + cv::Point2d(r, r), color, w);
      DrawLine(img, p + cv::Point2d(-r, r), p + cv::Point2d(r, -r), color, w);
      break;
    }
  }
}

double AxisScale::Unit(double v) const {
  if (log) {
    return (std::log10(v) - std::log10(ticks.lo)) / (std::log10(ticks.hi) - std::log10(ticks.lo));
  }
  return (v - ticks.lo) / (ticks.hi - ticks.lo);
}

AxisScale MakeScale(const Axis& axis, double data_lo, double data_hi, int target_ticks) {
  AxisScale scale;
  scale.log = axis.log;
  scale.reversed = axis.reversed;
  if (axis.log) {
    // 3% margin in log space, unless fixed
    const double l0 = std::log10(data_lo), l1 = std::log10(data_hi);
    const double pad = 0.03 * std::max(l1 - l0, 1e-3);
    const double lo = axis.min ? *axis.min : std::pow(10.0, l0 - pad);
    const double hi = axis.max ? *axis.max : std::pow(10.0, l1 + pad);
    scale.ticks = LogTicks(lo, std::max(lo, hi));
    return scale;
  }
  // a 4% margin on free sides (matplotlib's default look); ticks fall inside
  const double pad = 0.04 * (data_hi - data_lo);
  const double lo = axis.min ? *axis.min : data_lo - pad;
  const double hi = axis.max ? *axis.max : data_hi + pad;
  scale.ticks = LinearTicks(lo, std::max(lo, hi), target_ticks, false);
  return scale;
}

Panel::Panel(cv::Rect outer, AxisScale x, AxisScale y, double font_scale)
    : outer_(outer), x_(std::move(x)), y_(std::move(y)), font_scale_(font_scale) {
  int widest = 0, baseline = 0;
  for (const auto& label : y_.ticks.labels) {
    widest =
        std::max(widest, cv::getTextSize(label, kFont, 0.45 * font_scale_, 1, &baseline).width);
  }
  const int text_h = cv::getTextSize("Ag", kFont, 0.55 * font_scale_, 1, &baseline).height;
  const int left = static_cast<int>(12 * font_scale_) + widest + text_h + 2 * 8;
  const int bottom = static_cast<int>(2.0 * text_h + 30 * font_scale_);
  const int top = static_cast<int>(text_h + 26 * font_scale_);
  const int right = static_cast<int>(22 * font_scale_);
  area_ = cv::Rect(outer.x + left, outer.y + top, std::max(10, outer.width - left - right),
                   std::max(10, outer.height - top - bottom));
}

cv::Point2d Panel::ToPixel(double x, double y) const {
  const double u = x_.Unit(x), v = y_.Unit(y);
  // pixel centres: the plot area spans [area.x, area.x + width - 1]
  return {area_.x + u * (area_.width - 1),
          area_.y + (y_.reversed ? v : 1 - v) * (area_.height - 1)};
}

cv::Point2d Panel::ToClip(double x, double y) const {
  return ToPixel(x, y) - cv::Point2d(area_.x, area_.y);
}

void Panel::DrawAxes(cv::Mat& img, const std::string& title, const std::string& x_label,
                     const std::string& y_label) const {
  const double tick_font = 0.45 * font_scale_;
  const double label_font = 0.55 * font_scale_;
  const int tick_len = static_cast<int>(std::lround(5 * font_scale_));
  const int x0 = area_.x, y0 = area_.y, x1 = area_.x + area_.width - 1,
            y1 = area_.y + area_.height - 1;
  // grid and ticks
  for (size_t i = 0; i < x_.ticks.values.size(); ++i) {
    const double px = ToPixel(x_.ticks.values[i], y_.ticks.lo).x;
    DrawLine(img, {px, double(y0)}, {px, double(y1)}, kGrid, 1);
    DrawLine(img, {px, double(y1)}, {px, double(y1 + tick_len)}, kFrame, 1);
    DrawText(
        img, x_.ticks.labels[i],
        {static_cast<int>(std::lround(px)), y1 + tick_len + static_cast<int>(11 * font_scale_)},
        tick_font, kInk, Align::kCentre);
  }
  for (size_t i = 0; i < y_.ticks.values.size(); ++i) {
    const double py = ToPixel(x_.ticks.lo, y_.ticks.values[i]).y;
    DrawLine(img, {double(x0), py}, {double(x1), py}, kGrid, 1);
    DrawLine(img, {double(x0 - tick_len), py}, {double(x0), py}, kFrame, 1);
    DrawText(img, y_.ticks.labels[i], {x0 - tick_len - 4, static_cast<int>(std::lround(py))},
             tick_font, kInk, Align::kRight);
  }
  cv::rectangle(img, {x0, y0}, {x1, y1}, kFrame, 1, cv::LINE_AA);
  // labels and title
  int baseline = 0;
  const int text_h = cv::getTextSize("Ag", kFont, label_font, 1, &baseline).height;
  DrawText(img, x_label, {x0 + area_.width / 2, outer_.y + outer_.height - text_h}, label_font,
           kInk, Align::kCentre);
  DrawVerticalText(img, y_label, {outer_.x + text_h, y0 + area_.height / 2}, label_font, kInk);
  DrawText(img, title,
           {x0 + area_.width / 2, outer_.y + text_h + static_cast<int>(6 * font_scale_)},
           0.62 * font_scale_, kInk, Align::kCentre);
}

void DrawLegend(cv::Mat& img, const cv::Rect& area, const std::vector<LegendEntry>& entries,
                LegendPosition position, const std::vector<cv::Point2d>& points,
                double font_scale) {
  if (entries.empty() || position == LegendPosition::kNone) return;
  const double font = 0.45 * font_scale;
  int baseline = 0, widest = 0;
  for (const auto& e : entries) {
    widest = std::max(widest, cv::getTextSize(e.name, kFont, font, 1, &baseline).width);
  }
  const int row = static_cast<int>(std::lround(20 * font_scale));
  const int pad = static_cast<int>(std::lround(8 * font_scale));
  const int sample = static_cast<int>(std::lround(30 * font_scale));
  const cv::Size box(pad * 3 + sample + widest, pad * 2 + row * static_cast<int>(entries.size()));
  const int inset = static_cast<int>(std::lround(10 * font_scale));
  auto corner = [&](LegendPosition p) {
    const bool right = p == LegendPosition::kTopRight || p == LegendPosition::kBottomRight;
    const bool top = p == LegendPosition::kTopRight || p == LegendPosition::kTopLeft;
    return cv::Rect(right ? area.x + area.width - inset - box.width : area.x + inset,
                    top ? area.y + inset : area.y + area.height - inset - box.height, box.width,
                    box.height);
  };
  if (position == LegendPosition::kBest) {
    constexpr std::array<LegendPosition, 4> kOrder{
        LegendPosition::kTopRight, LegendPosition::kTopLeft, LegendPosition::kBottomRight,
        LegendPosition::kBottomLeft};
    size_t best = SIZE_MAX;
    for (LegendPosition p : kOrder) {
      const cv::Rect r = corner(p);
      const size_t covered = std::count_if(points.begin(), points.end(), [&](cv::Point2d q) {
        return q.x >= r.x && q.x <= r.x + r.width && q.y >= r.y && q.y <= r.y + r.height;
      });
      if (covered < best) {
        best = covered;
        position = p;
      }
    }
  }
  const cv::Rect r = corner(position);
  cv::rectangle(img, r, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::rectangle(img, r, cv::Scalar(190, 190, 190), 1);
  for (size_t i = 0; i < entries.size(); ++i) {
    const auto& e = entries[i];
    const double cy = r.y + pad + row * (i + 0.5);
    const cv::Point2d a(r.x + pad, cy), b(r.x + pad + sample, cy);
    if (e.line && e.dashed) DrawDashedPolyline(img, {a, b}, e.color, 2, 7, 4);
    if (e.line && !e.dashed) DrawLine(img, a, b, e.color, 2);
    DrawMarker(img, (a + b) * 0.5, e.marker, static_cast<int>(std::lround(4 * font_scale)),
               e.color);
    DrawText(img, e.name, {r.x + 2 * pad + sample, static_cast<int>(std::lround(cy))}, font, kInk);
  }
}

std::string EncodePng(const cv::Mat& img) { return emulator::EncodePng(img, 6); }

}  // namespace evtraj::plot::detail
