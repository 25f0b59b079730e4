#include "evtraj/emulator/osmesa_renderer.h"

#include <dlfcn.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include "evtraj/core/util/error.h"
#include "osmesa_module.h"

namespace evtraj::emulator {
namespace {

namespace fs = std::filesystem;

std::atomic<const osmesa_module::Api*> g_api{nullptr};

// The module's candidate paths, in the order documented in osmesa_renderer.h.
std::vector<std::string> ModuleCandidates() {
  std::vector<std::string> out;
  if (const char* env = std::getenv("EVTRAJ_OSMESA_MODULE"); env != nullptr && *env != 0) {
    out.emplace_back(env);
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) out.push_back((exe.parent_path() / osmesa_module::kFileName).string());
#ifdef EVTRAJ_OSMESA_MODULE_BUILD_PATH
  out.emplace_back(EVTRAJ_OSMESA_MODULE_BUILD_PATH);
#endif
  out.emplace_back(osmesa_module::kFileName);
  return out;
}

const osmesa_module::Api& LoadModule() {
  if (const auto* api = g_api.load(std::memory_order_acquire)) return *api;
  static std::mutex mutex;
  std::lock_guard lock(mutex);
  if (const auto* api = g_api.load(std::memory_order_acquire)) return *api;
  // llvmpipe rasterises on this thread unless the user chose otherwise: `emulate --threads`
  // parallelises over trajectories, and llvmpipe's own threads cost 1.2x the CPU seconds on the
  // 1 kHz chain (bench/README.md)
  setenv("LP_NUM_THREADS", "0", 0);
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
    using Entry = const osmesa_module::Api* (*)();
    auto entry = reinterpret_cast<Entry>(dlsym(handle, osmesa_module::kEntryPoint));
    const osmesa_module::Api* api = entry != nullptr ? entry() : nullptr;
    if (api == nullptr || api->abi_version != osmesa_module::kAbiVersion) {
      tried += "\n  " + path + ": not an evtraj OSMesa module of ABI version " +
               std::to_string(osmesa_module::kAbiVersion);
      dlclose(handle);
      continue;
    }
    g_api.store(api, std::memory_order_release);  // the handle stays open for the process
    return *api;
  }
  Fail("OSMesa renderer: cannot load ", osmesa_module::kFileName,
       " (set EVTRAJ_OSMESA_MODULE to its path, or use --renderer analytic); tried:", tried);
}

}  // namespace

std::array<double, 16> OsmesaRenderer::ProjectionMatrix(const scene::CameraModel& camera,
                                                        double near_m, double far_m) {
  return osmesa_module::ProjectionMatrix(camera, near_m, far_m);
}

bool OsmesaRenderer::ModuleLoaded() { return g_api.load() != nullptr; }

OsmesaRenderer::OsmesaRenderer(const scene::SceneModel& scene) : scene_(scene) {
  const auto& cam = scene.camera;
  EVTRAJ_CHECK(cam.width_px > 0 && cam.height_px > 0 && cam.width_px <= 8192 &&
                   cam.height_px <= 8192 && cam.fx_px > 0 && cam.fy_px > 0,
               "OSMesa renderer: camera needs a size within 1..8192 px and positive focal "
               "lengths, got ",
               cam.width_px, "x", cam.height_px, " fx=", cam.fx_px, " fy=", cam.fy_px);
  for (double d : cam.distortion) {
    EVTRAJ_CHECK(d == 0,
                 "OSMesa renderer: lens distortion is not modelled (camera distortion "
                 "must be all zero; use the analytic renderer)");
  }
  const osmesa_module::Api& api = LoadModule();
  std::string error;
  context_ = api.create(&scene_, &error);
  EVTRAJ_CHECK(context_ != nullptr, error);
}

OsmesaRenderer::~OsmesaRenderer() {
  if (context_ != nullptr) g_api.load()->destroy(context_);
}

void OsmesaRenderer::DrawRegion(const scene::SceneSnapshot& snapshot, std::span<float> luminance,
                                const PixelRect& region) {
  std::string error;
  EVTRAJ_CHECK(g_api.load()->draw(context_, &snapshot, &region, luminance.data(), &error), error);
}

}  // namespace evtraj::emulator
