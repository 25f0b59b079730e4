#include "evtraj/emulator/video_input.h"

#include <time.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <fstream>
#include <functional>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "evtraj/core/util/error.h"
#include "evtraj/core/util/progress.h"
#include "evtraj/emulator/image_io.h"

namespace evtraj::emulator {
namespace fs = std::filesystem;

void VideoEmulationOptions::Validate() const {
  EVTRAJ_CHECK(video_path.empty() != frames_dir.empty(),
               "video emulation: give exactly one of a video file and a frames folder");
  EVTRAJ_CHECK(std::isfinite(fps) && fps >= 0 && fps <= 1e6,
               "video emulation: fps must be in [0, 1e6] Hz (0 = from the input), got ", fps);
  pixel.Validate();
}

namespace {

// Grey luminance in 0..255 DN as float.
void ToLuminance(const cv::Mat& image, cv::Mat* out) {
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  } else {
    grey = image;
  }
  const double scale = grey.depth() == CV_16U  ? 255.0 / 65535.0
                       : grey.depth() == CV_8U ? 1.0
                                               : 255.0;
  grey.convertTo(*out, CV_32F, scale);
}

std::vector<fs::path> ListImages(const fs::path& dir) {
  EVTRAJ_CHECK(fs::is_directory(dir), "video emulation: ", dir, " is not a directory");
  std::vector<fs::path> images;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" ||
                                ext == ".tif" || ext == ".tiff"))
      images.push_back(e.path());
  }
  std::sort(images.begin(), images.end());
  EVTRAJ_CHECK(images.size() >= 2, "video emulation: ", dir, " holds ", images.size(),
               " image(s); need at least 2 frames");
  return images;
}

std::vector<int64_t> ReadTimestamps(const fs::path& path, size_t count) {
  std::ifstream in(path);
  EVTRAJ_CHECK(in, "video emulation: cannot open ", path);
  std::vector<int64_t> t;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream s(line);
    int64_t v = 0;
    std::string rest;
    EVTRAJ_CHECK((s >> v) && !(s >> rest), "video emulation: ", path, ":", line_no,
                 ": expected one integer time in microseconds, got '", line, "'");
    EVTRAJ_CHECK(t.empty() || v > t.back(), "video emulation: ", path, ":", line_no, ": time ", v,
                 " us does not increase");
    t.push_back(v);
  }
  EVTRAJ_CHECK(t.size() == count, "video emulation: ", path, " has ", t.size(), " timestamps for ",
               count, " images");
  return t;
}

}  // namespace

namespace {

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Frames decoded and converted on their own thread, handed over in order through a few
// reused slots.
class FrameQueue {
 public:
  struct Slot {
    cv::Mat luminance;
    int64_t t_us = 0;
    std::string source;
  };

  // The decoder: fills a slot and returns true, or returns false at the end of the input.
  using Decode = std::function<bool(Slot*)>;

  explicit FrameQueue(Decode decode) : decode_(std::move(decode)) {
    thread_ = std::thread([this] { Produce(); });
  }
  ~FrameQueue() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    changed_.notify_all();
    thread_.join();
  }

  // The next frame (valid until the next call), or nullptr at the end; rethrows decoder errors.
  const Slot* Next() {
    std::unique_lock lock(mutex_);
    if (taken_) {
      // the previous frame is done with: its slot is free again
      ++read_;
      taken_ = false;
      changed_.notify_all();
    }
    changed_.wait(lock, [&] { return read_ < written_ || done_; });
    if (read_ < written_) {
      taken_ = true;
      return &slots_[read_ % kSlots];
    }
    if (error_) std::rethrow_exception(error_);
    return nullptr;
  }

 private:
  static constexpr size_t kSlots = 3;

  void Produce() {
    try {
      while (true) {
        size_t index;
        {
          std::unique_lock lock(mutex_);
          changed_.wait(lock, [&] { return stop_ || written_ - read_ < kSlots; });
          if (stop_) break;
          index = written_ % kSlots;
        }
        if (!decode_(&slots_[index])) break;
        std::lock_guard lock(mutex_);
        ++written_;
        changed_.notify_all();
      }
    } catch (...) {
      std::lock_guard lock(mutex_);
      error_ = std::current_exception();
    }
    std::lock_guard lock(mutex_);
    done_ = true;
    changed_.notify_all();
  }

  Decode decode_;
  std::array<Slot, kSlots> slots_;
  std::mutex mutex_;
  std::condition_variable changed_;
  size_t written_ = 0, read_ = 0;
  bool taken_ = false, done_ = false, stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace

VideoEmulation EmulateVideo(const VideoEmulationOptions& options) {
  options.Validate();
  VideoEmulation out;
  std::unique_ptr<PixelModel> model;
  auto run = [&](FrameQueue& queue, Progress& progress) {
    while (const FrameQueue::Slot* slot = queue.Next()) {
      const cv::Mat& luminance = slot->luminance;
      EVTRAJ_CHECK(luminance.isContinuous(), "video emulation: internal: non-continuous frame");
      const std::span<const float> pixels(luminance.ptr<float>(),
                                          static_cast<size_t>(luminance.total()));
      const double cpu0 = ThreadCpuSeconds();
      if (!model) {
        model = std::make_unique<PixelModel>(luminance.cols, luminance.rows, options.pixel);
        out.events = EventPacket(luminance.cols, luminance.rows);
        model->Reset(pixels, slot->t_us);
        out.t_begin_us = slot->t_us;
      } else {
        EVTRAJ_CHECK(luminance.cols == model->width() && luminance.rows == model->height(),
                     "video emulation: ", slot->source, " is ", luminance.cols, "x", luminance.rows,
                     ", the first frame was ", model->width(), "x", model->height());
        model->Step(pixels, slot->t_us, &out.events);
      }
      out.pixel_model_cpu_s += ThreadCpuSeconds() - cpu0;
      out.t_end_us = slot->t_us;
      ++out.frames;
      progress.Advance();
    }
    progress.Finish();
  };

  if (!options.video_path.empty()) {
    EVTRAJ_CHECK(fs::exists(options.video_path), "video emulation: ", options.video_path,
                 " does not exist");
    VideoReader capture(options.video_path);
    const double fps = options.fps > 0 ? options.fps : capture.fps();
    EVTRAJ_CHECK(std::isfinite(fps) && fps > 0, "video emulation: ", options.video_path,
                 " does not state its frame rate; give --fps");
    const double stated = capture.frame_count();
    const auto total = std::isfinite(stated) && stated > 0 ? static_cast<int64_t>(stated) : 1;
    Progress progress("emulate video", std::max<int64_t>(total, 1), "frames", options.quiet);
    cv::Mat image;
    int64_t k = 0;
    FrameQueue queue([&](FrameQueue::Slot* slot) {
      if (!capture.Read(&image)) return false;
      ToLuminance(image, &slot->luminance);
      slot->t_us = static_cast<int64_t>(std::llround(static_cast<double>(k) * 1e6 / fps));
      slot->source = options.video_path.string() + " frame " + std::to_string(k);
      ++k;
      return true;
    });
    run(queue, progress);
    EVTRAJ_CHECK(out.frames >= 2, "video emulation: ", options.video_path, " gave ", out.frames,
                 " frame(s); need at least 2");
    return out;
  }

  const std::vector<fs::path> images = ListImages(options.frames_dir);
  std::vector<int64_t> times(images.size());
  if (options.fps > 0) {
    for (size_t k = 0; k < images.size(); ++k)
      times[k] = static_cast<int64_t>(std::llround(static_cast<double>(k) * 1e6 / options.fps));
  } else {
    const fs::path stamps = options.frames_dir / "timestamps.txt";
    EVTRAJ_CHECK(fs::exists(stamps), "video emulation: ", options.frames_dir,
                 " has no timestamps.txt; give --fps");
    times = ReadTimestamps(stamps, images.size());
  }
  Progress progress("emulate frames", static_cast<int64_t>(images.size()), "frames", options.quiet);
  size_t k = 0;
  FrameQueue queue([&](FrameQueue::Slot* slot) {
    if (k == images.size()) return false;
    const cv::Mat image = ReadImage(images[k]);
    ToLuminance(image, &slot->luminance);
    slot->t_us = times[k];
    slot->source = images[k].string();
    ++k;
    return true;
  });
  run(queue, progress);
  return out;
}

}  // namespace evtraj::emulator
