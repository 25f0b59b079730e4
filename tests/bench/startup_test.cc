// `evtraj --version`, `--help` and `info` start without OSMesa/LLVM, OpenCV's image codecs and
// video I/O and what they pull in (ffmpeg, GDAL): those load (dlopen) only when a run renders or
// reads or writes an image. Checked with the dynamic loader's own trace (LD_DEBUG=libs), and
// against a run that does load them, so that the check cannot pass on a silent trace.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "evtraj/core/events/event_file.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/emulator/image_io.h"

namespace evtraj {
namespace {

namespace fs = std::filesystem;

// The shared libraries the loader initialised for `evtraj args` ("calling init: PATH" lines).
std::vector<std::string> LoadedLibraries(const std::string& args) {
  const std::string command =
      "LD_DEBUG=libs " + std::string(EVTRAJ_BINARY) + " " + args + " 2>&1 >/dev/null";
  std::FILE* pipe = popen(command.c_str(), "r");
  std::string output;
  std::array<char, 4096> buf;
  for (size_t n; pipe != nullptr && (n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0;)
    output.append(buf.data(), n);
  if (pipe != nullptr) pclose(pipe);
  std::vector<std::string> libs;
  const std::string marker = "calling init: ";
  for (size_t p = output.find(marker); p != std::string::npos; p = output.find(marker, p + 1)) {
    const size_t end = output.find('\n', p);
    libs.push_back(output.substr(p + marker.size(), end - p - marker.size()));
  }
  return libs;
}

bool AnyContains(const std::vector<std::string>& libs, const std::string& name) {
  for (const std::string& l : libs)
    if (l.find(name) != std::string::npos) return true;
  return false;
}

const char* const kHeavy[] = {
    "libOSMesa",  "libLLVM", "libopencv_imgcodecs", "libopencv_videoio",
    "libavcodec", "libgdal", "libevtraj_osmesa",    "libevtraj_opencv_io"};

TEST(Startup, VersionHelpAndInfoLoadNoRendererCodecOrVideoLibrary) {
  const fs::path tmp = fs::temp_directory_path() / ("evtraj_startup_" + std::to_string(getpid()));
  fs::create_directories(tmp);
  EventPacket events(32, 32);
  for (int i = 0; i < 50; ++i) events.Push({10 * i, static_cast<uint16_t>(i % 32), 3, 1});
  WriteEvents(tmp / "a.raw", events, EventFormat::kEvt2);
  for (const std::string& args :
       std::vector<std::string>{"--version", "--help", "info " + (tmp / "a.raw").string()}) {
    const std::vector<std::string> libs = LoadedLibraries(args);
    ASSERT_GT(libs.size(), 3u) << args << ": no loader trace";
    for (const char* heavy : kHeavy)
      EXPECT_FALSE(AnyContains(libs, heavy)) << args << ": " << heavy;
  }

  // the control: reading image frames does load the codecs, through the module
  const fs::path frames = tmp / "frames";
  fs::create_directories(frames);
  const std::string png = emulator::EncodePng(cv::Mat(2, 2, CV_8UC1, cv::Scalar(100)));
  WriteFileAtomic(frames / "0.png", png);
  WriteFileAtomic(frames / "1.png", png);
  const std::vector<std::string> libs = LoadedLibraries(
      "emulate --frames " + frames.string() + " --fps 100 --quiet --out " + (tmp / "out").string());
  EXPECT_TRUE(AnyContains(libs, "libevtraj_opencv_io")) << "the control run loaded no module";
  EXPECT_TRUE(AnyContains(libs, "libopencv_imgcodecs"));
  fs::remove_all(tmp);
}

}  // namespace
}  // namespace evtraj
