#include "evtraj/emulator/image_io.h"

#include <dlfcn.h>

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <vector>

#include "evtraj/core/util/error.h"
#include "opencv_io_module.h"

namespace evtraj::emulator {
namespace {

namespace fs = std::filesystem;
namespace api = opencv_io_module;

std::atomic<const api::Api*> g_api{nullptr};

// The module's candidate paths, in the order documented in image_io.h.
std::vector<std::string> ModuleCandidates() {
  std::vector<std::string> out;
  if (const char* env = std::getenv("EVTRAJ_OPENCV_IO_MODULE"); env != nullptr && *env != 0)
    out.emplace_back(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) out.push_back((exe.parent_path() / api::kFileName).string());
#ifdef EVTRAJ_OPENCV_IO_MODULE_BUILD_PATH
  out.emplace_back(EVTRAJ_OPENCV_IO_MODULE_BUILD_PATH);
#endif
  out.emplace_back(api::kFileName);
  return out;
}

const api::Api& Module() {
  if (const auto* a = g_api.load(std::memory_order_acquire)) return *a;
  static std::mutex mutex;
  std::lock_guard lock(mutex);
  if (const auto* a = g_api.load(std::memory_order_acquire)) return *a;
  std::string tried;
  for (const std::string& path : ModuleCandidates()) {
    const bool bare = path.find('/') == std::string::npos;
    if (!bare && !fs::exists(path)) {
      tried += "\n  " + path + ": no such file";
      continue;
    }
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) {
      tried += "\n  " + path + ": " + dlerror();
      continue;
    }
    using Entry = const api::Api* (*)();
    auto entry = reinterpret_cast<Entry>(dlsym(handle, api::kEntryPoint));
    const api::Api* a = entry != nullptr ? entry() : nullptr;
    if (a == nullptr || a->abi_version != api::kAbiVersion) {
      tried += "\n  " + path + ": not an evtraj OpenCV I/O module of ABI version " +
               std::to_string(api::kAbiVersion);
      dlclose(handle);
      continue;
    }
    g_api.store(a, std::memory_order_release);  // the handle stays open for the process
    return *a;
  }
  Fail("image/video I/O: cannot load ", api::kFileName,
       " (set EVTRAJ_OPENCV_IO_MODULE to its path); tried:", tried);
}

}  // namespace

std::string EncodePng(const cv::Mat& image, int compression) {
  EVTRAJ_CHECK(compression >= -1 && compression <= 9, "PNG: compression must be -1..9, got ",
               compression);
  std::string png, error;
  EVTRAJ_CHECK(Module().encode_png(&image, compression, &png, &error), "PNG encoding of a ",
               image.cols, "x", image.rows, " image failed: ", error);
  return png;
}

cv::Mat ReadImage(const fs::path& path) {
  EVTRAJ_CHECK(fs::exists(path), path.string(), ": no such image file");
  cv::Mat image;
  std::string error;
  EVTRAJ_CHECK(Module().read_image(path.c_str(), &image, &error), path.string(),
               ": cannot read the image: ", error);
  return image;
}

VideoReader::VideoReader(const fs::path& path) {
  EVTRAJ_CHECK(fs::exists(path), path.string(), ": no such video file");
  std::string error;
  video_ = Module().open_video(path.c_str(), &fps_, &frame_count_, &error);
  EVTRAJ_CHECK(video_ != nullptr, path.string(), ": ", error);
}

VideoReader::~VideoReader() {
  if (video_ != nullptr) Module().close_video(video_);
}

bool VideoReader::Read(cv::Mat* frame) { return Module().read_frame(video_, frame); }

MjpgWriter::MjpgWriter(const fs::path& path, double fps, int width, int height)
    : path_(path.string()) {
  std::string error;
  writer_ = Module().open_mjpg_writer(path_.c_str(), fps, width, height, &error);
  EVTRAJ_CHECK(writer_ != nullptr, path_, ": ", error);
}

MjpgWriter::~MjpgWriter() { Close(); }

void MjpgWriter::Write(const cv::Mat& frame) {
  EVTRAJ_CHECK(writer_ != nullptr, path_, ": write after Close()");
  std::string error;
  EVTRAJ_CHECK(Module().write_frame(writer_, &frame, &error), path_,
               ": cannot write a frame: ", error);
}

void MjpgWriter::Close() {
  if (writer_ != nullptr) Module().close_writer(writer_);
  writer_ = nullptr;
}

bool ImageIoModuleLoaded() { return g_api.load() != nullptr; }

}  // namespace evtraj::emulator
