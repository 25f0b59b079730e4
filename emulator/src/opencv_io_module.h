// The interface between the program (which links only OpenCV's core and imgproc) and the
// OpenCV I/O module (libevtraj_opencv_io.so: imgcodecs and videoio with their ~240 shared
// libraries, ffmpeg and GDAL among them), loaded with dlopen by the first image or video
// read or write (image_io.h). Both sides are built from this tree by the same compiler against
// the same libopencv_core, so cv::Mat crosses by pointer; the ABI version guards against a
// stale module.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace evtraj::emulator::opencv_io_module {

constexpr int kAbiVersion = 1;
constexpr const char* kEntryPoint = "evtraj_opencv_io_module_api";
constexpr const char* kFileName = "libevtraj_opencv_io.so";

// Every function returns false (or nullptr) with *error set on failure, and throws nothing.
struct Api {
  int abi_version;
  // PNG bytes of `image` (8- or 16-bit, 1, 3 or 4 channels); compression 0..9, or -1 for
  // OpenCV's default.
  bool (*encode_png)(const cv::Mat* image, int compression, std::string* png, std::string* error);
  // cv::imread with IMREAD_ANYDEPTH | IMREAD_ANYCOLOR.
  bool (*read_image)(const char* path, cv::Mat* image, std::string* error);
  // A cv::VideoCapture on `path`, its CAP_PROP_FPS and CAP_PROP_FRAME_COUNT.
  void* (*open_video)(const char* path, double* fps, double* frame_count, std::string* error);
  // The next frame; false at the end of the video.
  bool (*read_frame)(void* video, cv::Mat* frame);
  void (*close_video)(void* video);
  // A cv::VideoWriter (OpenCV's own MJPG/AVI writer) of 8-bit BGR frames.
  void* (*open_mjpg_writer)(const char* path, double fps, int width, int height,
                            std::string* error);
  bool (*write_frame)(void* writer, const cv::Mat* frame, std::string* error);
  void (*close_writer)(void* writer);
};

}  // namespace evtraj::emulator::opencv_io_module
