#include "evtraj/emulator/preview.h"

#include <algorithm>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/emulator/image_io.h"

namespace evtraj::emulator {
namespace {

// White canvas; each pixel darkens towards red (net ON) or blue (net OFF) with its count.
cv::Mat EventImage(std::span<const Event> events, int width, int height, int full_scale) {
  cv::Mat on(height, width, CV_32S, cv::Scalar(0)), off(height, width, CV_32S, cv::Scalar(0));
  for (const Event& e : events) ++(e.polarity ? on : off).at<int>(e.y, e.x);
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const int n_on = on.at<int>(y, x), n_off = off.at<int>(y, x);
      if (n_on + n_off == 0) continue;
      const double k = std::min(1.0, static_cast<double>(n_on + n_off) / full_scale);
      const auto fade = static_cast<uint8_t>(255 * (1 - 0.85 * k));
      // BGR
      image.at<cv::Vec3b>(y, x) =
          n_on >= n_off ? cv::Vec3b(fade, fade, 255) : cv::Vec3b(255, fade, fade);
    }
  }
  return image;
}

}  // namespace

std::string PreviewPng(const EventPacket& events, const std::vector<PixelPoint>& path, int scale) {
  EVTRAJ_CHECK(scale >= 1 && scale <= 16, "preview: scale must be in 1..16, got ", scale);
  cv::Mat image = EventImage(events.events(), events.width(), events.height(), 8);
  cv::Mat big;
  cv::resize(image, big, cv::Size(), scale, scale, cv::INTER_NEAREST);
  std::vector<cv::Point> points;
  constexpr int kShift = 4;  // sub-pixel drawing
  for (const PixelPoint& p : path) {
    points.emplace_back(static_cast<int>(std::lround((p.u_px + 0.5) * scale * (1 << kShift))),
                        static_cast<int>(std::lround((p.v_px + 0.5) * scale * (1 << kShift))));
  }
  if (points.size() >= 2) {
    cv::polylines(big, points, false, cv::Scalar(0, 160, 0), 1, cv::LINE_AA, kShift);
  }
  return EncodePng(big);
}

void WriteEventVideo(const std::filesystem::path& path, const EventPacket& events,
                     int64_t t_begin_us, int64_t t_end_us, int64_t frame_us, double playback_fps) {
  EVTRAJ_CHECK(frame_us > 0, "event video: frame_us must be > 0, got ", frame_us);
  EVTRAJ_CHECK(playback_fps > 0, "event video: playback_fps must be > 0, got ", playback_fps);
  // OpenCV picks the container from the extension: keep .avi on the temporary name
  std::filesystem::path tmp = path;
  tmp.replace_extension(".tmp.avi");
  {
    MjpgWriter writer(tmp, playback_fps, events.width(), events.height());
    for (int64_t t = t_begin_us; t < t_end_us; t += frame_us) {
      writer.Write(EventImage(events.Slice(t, t + frame_us), events.width(), events.height(), 2));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    Fail("event video: cannot rename ", tmp, " to ", path, ": ", ec.message());
  }
}

}  // namespace evtraj::emulator
