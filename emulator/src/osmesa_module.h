// The interface between OsmesaRenderer (in the program, no GL) and the OSMesa module
// (libevtraj_osmesa.so, loaded with dlopen when rendering starts). Both sides are built from
// this tree by the same compiler, so C++ types cross by pointer; the ABI version guards against
// a stale module.
#pragma once

#include <array>
#include <string>

#include "evtraj/emulator/region.h"
#include "evtraj/scene/ground_truth.h"
#include "evtraj/scene/scene.h"

namespace evtraj::emulator::osmesa_module {

constexpr int kAbiVersion = 3;
constexpr const char* kEntryPoint = "evtraj_osmesa_module_api";
constexpr const char* kFileName = "libevtraj_osmesa.so";

struct Api {
  int abi_version;
  // A drawing context for the scene (a GL context and its own colour buffer), or nullptr with
  // *error set.
  void* (*create)(const scene::SceneModel* scene, std::string* error);
  void (*destroy)(void* context);
  // Draws `region` of the scene at `snapshot` and writes its luminances into the whole-frame,
  // row-major `luminance`; false with *error set on failure.
  bool (*draw)(void* context, const scene::SceneSnapshot* snapshot, const PixelRect* region,
               float* luminance, std::string* error);
};

// The GL projection matrix (column-major) for the camera's intrinsics: maps the camera's
// pixel centre (u, v) to GL window coordinates (u + 0.5, height - v - 0.5).
inline std::array<double, 16> ProjectionMatrix(const scene::CameraModel& cam, double n, double f) {
  // GL eye frame = camera frame with y and z flipped; GL window x = u + 0.5 and
  // y = H - (v + 0.5) for pixel centres at integer (u, v) (derivation: docs/emulator.md)
  const double w = cam.width_px, h = cam.height_px;
  std::array<double, 16> m{};  // column-major
  m[0] = 2 * cam.fx_px / w;
  m[8] = 1 - 2 * (cam.cx_px + 0.5) / w;
  m[5] = 2 * cam.fy_px / h;
  m[9] = 2 * (cam.cy_px + 0.5) / h - 1;
  m[10] = -(f + n) / (f - n);
  m[14] = -2 * f * n / (f - n);
  m[11] = -1;
  return m;
}

}  // namespace evtraj::emulator::osmesa_module
