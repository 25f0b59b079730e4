// The pixel model on footage (`evtraj emulate --frames/--video`), whose image and video I/O
// goes through the dlopen'ed OpenCV module (image_io.h): frames written as PNG and read back
// give exactly the events of the pixel model run on the same frames in memory; an MJPG video
// of them gives every frame at its stated rate and the events of its decoded frames.
#include "evtraj/emulator/video_input.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/emulator/image_io.h"
#include "evtraj/emulator/pixel_model.h"

namespace evtraj::emulator {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 96, kHeight = 64, kFrames = 40;
constexpr int64_t kFrameUs = 2000;

// A dark disk of radius 6 px crossing a bright background, 1.5 px per frame.
cv::Mat DiskFrame(int k) {
  cv::Mat grey(kHeight, kWidth, CV_8UC1);
  const double cx = 10 + 1.5 * k, cy = 30 + 0.4 * k;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x)
      grey.at<uint8_t>(y, x) = std::hypot(x - cx, y - cy) < 6 ? 40 : 200;
  return grey;
}

// The pixel model on grey frames in memory, no file in between: the independent truth.
EventPacket EventsOf(const std::vector<cv::Mat>& frames, const PixelModelOptions& options) {
  PixelModel model(kWidth, kHeight, options);
  EventPacket events(kWidth, kHeight);
  for (size_t k = 0; k < frames.size(); ++k) {
    cv::Mat luminance;
    frames[k].convertTo(luminance, CV_32F);
    const std::span<const float> pixels(luminance.ptr<float>(), luminance.total());
    if (k == 0)
      model.Reset(pixels, 0);
    else
      model.Step(pixels, static_cast<int64_t>(k) * kFrameUs, &events);
  }
  return events;
}

std::vector<cv::Mat> DiskFrames() {
  std::vector<cv::Mat> frames;
  for (int k = 0; k < kFrames; ++k) frames.push_back(DiskFrame(k));
  return frames;
}

fs::path Scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("evtraj_video_input_" + name + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(VideoInput, PngFramesGiveTheEventsOfTheSameFramesInMemory) {
  const fs::path dir = Scratch("frames");
  std::ofstream stamps(dir / "timestamps.txt");
  for (int k = 0; k < kFrames; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%03d.png", k);
    WriteFileAtomic(dir / name, EncodePng(DiskFrame(k)));
    stamps << k * kFrameUs << "\n";
  }
  stamps.close();
  EXPECT_TRUE(ImageIoModuleLoaded());
  // the PNG decodes to the frame it encodes
  const cv::Mat back = ReadImage(dir / "frame_007.png");
  ASSERT_EQ(back.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(back, DiskFrame(7), cv::NORM_INF), 0);

  VideoEmulationOptions options;
  options.frames_dir = dir;
  options.pixel.seed = 5;  // default noise: the same seed must give the same noise events
  options.quiet = true;
  const VideoEmulation got = EmulateVideo(options);
  const EventPacket want = EventsOf(DiskFrames(), options.pixel);
  EXPECT_EQ(got.frames, kFrames);
  EXPECT_EQ(got.t_end_us, (kFrames - 1) * kFrameUs);
  ASSERT_GT(want.size(), 500u);
  ASSERT_EQ(got.events.size(), want.size());
  EXPECT_TRUE(std::equal(want.begin(), want.end(), got.events.begin()));
  fs::remove_all(dir);
}

TEST(VideoInput, MjpgVideoGivesEveryFrameAtItsRate) {
  const fs::path dir = Scratch("video");
  const fs::path video = dir / "disk.avi";
  {
    MjpgWriter writer(video, 1e6 / kFrameUs, kWidth, kHeight);
    for (int k = 0; k < kFrames; ++k) {
      cv::Mat bgr;
      cv::merge(std::vector<cv::Mat>(3, DiskFrame(k)), bgr);
      writer.Write(bgr);
    }
  }
  VideoEmulationOptions options;
  options.video_path = video;
  options.pixel = CleanPixelOptions();
  options.quiet = true;
  const VideoEmulation got = EmulateVideo(options);
  EXPECT_EQ(got.frames, kFrames);
  EXPECT_EQ(got.t_end_us, (kFrames - 1) * kFrameUs);  // the rate the file states
  // JPEG is lossy: the truth is the pixel model on the frames as decoded, in grey
  std::vector<cv::Mat> decoded;
  VideoReader reader(video);
  EXPECT_NEAR(reader.fps(), 1e6 / kFrameUs, 1e-6);
  for (cv::Mat bgr; reader.Read(&bgr);) {
    cv::Mat grey;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    decoded.push_back(grey);
  }
  ASSERT_EQ(decoded.size(), static_cast<size_t>(kFrames));
  const EventPacket want = EventsOf(decoded, options.pixel);
  ASSERT_GT(want.size(), 500u);
  ASSERT_EQ(got.events.size(), want.size());
  EXPECT_TRUE(std::equal(want.begin(), want.end(), got.events.begin()));
  fs::remove_all(dir);
}

TEST(VideoInput, UnreadableInputsNameTheFile) {
  const fs::path dir = Scratch("bad");
  WriteFileAtomic(dir / "a.png", EncodePng(DiskFrame(0)));
  WriteFileAtomic(dir / "b.png", "not a PNG");
  VideoEmulationOptions options;
  options.frames_dir = dir;
  options.fps = 100;
  options.quiet = true;
  try {
    EmulateVideo(options);
    ADD_FAILURE() << "a broken PNG was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "b.png").string()), std::string::npos) << e.what();
  }
  options.frames_dir.clear();
  options.video_path = dir / "b.png";
  try {
    EmulateVideo(options);
    ADD_FAILURE() << "a broken video was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("b.png"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace evtraj::emulator
