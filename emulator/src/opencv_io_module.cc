// libevtraj_opencv_io.so: OpenCV's image codecs and video I/O behind the C entry point of
// opencv_io_module.h, so that only the runs that read or write images and videos load them.
#include "opencv_io_module.h"

#include <exception>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <vector>

namespace evtraj::emulator {
namespace {

bool EncodePng(const cv::Mat* image, int compression, std::string* png, std::string* error) {
  try {
    std::vector<int> params;
    if (compression >= 0) params = {cv::IMWRITE_PNG_COMPRESSION, compression};
    std::vector<uint8_t> bytes;
    if (!cv::imencode(".png", *image, bytes, params)) {
      *error = "PNG encoding failed";
      return false;
    }
    png->assign(bytes.begin(), bytes.end());
    return true;
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
}

bool ReadImage(const char* path, cv::Mat* image, std::string* error) {
  try {
    *image = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
    if (image->empty()) *error = "not a readable image";
    return !image->empty();
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
}

void* OpenVideo(const char* path, double* fps, double* frame_count, std::string* error) {
  try {
    auto capture = std::make_unique<cv::VideoCapture>(path);
    if (!capture->isOpened()) {
      *error = "cannot open the video";
      return nullptr;
    }
    *fps = capture->get(cv::CAP_PROP_FPS);
    *frame_count = capture->get(cv::CAP_PROP_FRAME_COUNT);
    return capture.release();
  } catch (const std::exception& e) {
    *error = e.what();
    return nullptr;
  }
}

bool ReadFrame(void* video, cv::Mat* frame) {
  try {
    return static_cast<cv::VideoCapture*>(video)->read(*frame);
  } catch (const std::exception&) {
    return false;
  }
}

void CloseVideo(void* video) { delete static_cast<cv::VideoCapture*>(video); }

void* OpenMjpgWriter(const char* path, double fps, int width, int height, std::string* error) {
  try {
    auto writer = std::make_unique<cv::VideoWriter>(path, cv::CAP_OPENCV_MJPEG,
                                                    cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                                                    fps, cv::Size(width, height), true);
    if (!writer->isOpened()) {
      *error = "cannot open for writing (MJPG/AVI)";
      return nullptr;
    }
    return writer.release();
  } catch (const std::exception& e) {
    *error = e.what();
    return nullptr;
  }
}

bool WriteFrame(void* writer, const cv::Mat* frame, std::string* error) {
  try {
    static_cast<cv::VideoWriter*>(writer)->write(*frame);
    return true;
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
}

void CloseWriter(void* writer) { delete static_cast<cv::VideoWriter*>(writer); }

constexpr opencv_io_module::Api kApi = {opencv_io_module::kAbiVersion,
                                        &EncodePng,
                                        &ReadImage,
                                        &OpenVideo,
                                        &ReadFrame,
                                        &CloseVideo,
                                        &OpenMjpgWriter,
                                        &WriteFrame,
                                        &CloseWriter};

}  // namespace
}  // namespace evtraj::emulator

extern "C" __attribute__((visibility("default"))) const evtraj::emulator::opencv_io_module::Api*
evtraj_opencv_io_module_api() {
  return &evtraj::emulator::kApi;
}
