// Image and video files through OpenCV's imgcodecs and videoio, which live in a separately
// linked module, libevtraj_opencv_io.so, loaded (dlopen) by the first call here: a program that
// never reads or writes an image or a video (`evtraj --version`, `info`, `sample`, `train`)
// never loads them and their ~240 shared libraries (ffmpeg, GDAL, ...). The module is looked
// for, in order, at $EVTRAJ_OPENCV_IO_MODULE, beside the running program, at its build path
// and on the library search path. Every function throws evtraj::Error naming the file (or the
// module and the paths tried) on failure. Thread-safe: the module loads once.
#pragma once

#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

namespace evtraj::emulator {

// PNG bytes of an 8- or 16-bit image of 1, 3 (BGR) or 4 (BGRA) channels; compression 0..9, or
// -1 for OpenCV's default.
std::string EncodePng(const cv::Mat& image, int compression = -1);

// An image file (.png .jpg .bmp .tif ...) as stored: its depth and channels (BGR order).
cv::Mat ReadImage(const std::filesystem::path& path);

// Frames of a video file (any format OpenCV's videoio reads), in order.
class VideoReader {
 public:
  explicit VideoReader(const std::filesystem::path& path);
  ~VideoReader();
  VideoReader(const VideoReader&) = delete;
  VideoReader& operator=(const VideoReader&) = delete;

  // The rate and frame count the file states (0 or NaN when it states none).
  double fps() const { return fps_; }
  double frame_count() const { return frame_count_; }
  // The next frame (BGR); false at the end.
  bool Read(cv::Mat* frame);

 private:
  void* video_ = nullptr;
  double fps_ = 0, frame_count_ = 0;
};

// An MJPG .avi of 8-bit BGR frames of one size (OpenCV's own writer, no codec library).
class MjpgWriter {
 public:
  MjpgWriter(const std::filesystem::path& path, double fps, int width, int height);
  ~MjpgWriter();
  MjpgWriter(const MjpgWriter&) = delete;
  MjpgWriter& operator=(const MjpgWriter&) = delete;

  void Write(const cv::Mat& frame);
  // Finishes the file (also done by the destructor).
  void Close();

 private:
  std::string path_;
  void* writer_ = nullptr;
};

// True when libevtraj_opencv_io.so has been loaded into this process.
bool ImageIoModuleLoaded();

}  // namespace evtraj::emulator
