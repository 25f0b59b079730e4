// The OSMesa off-screen renderer (GL 2.1 with GLSL 1.20 in llvmpipe, no display, no GPU): the
// realistic-path renderer of `evtraj emulate`. Same world and rules as the analytic renderer
// (renderer.h): the balls are exact spheres cast per pixel in a fragment shader (a quad over
// their image bound, at their exact depth), and the floor and the table top test per pixel
// whether their point's ray towards the light meets a ball; the table's sides are fixed-function.
// Lens distortion is not modelled (the constructor refuses a distorted camera).
//
// The GL code lives in a separately linked module, libevtraj_osmesa.so, loaded (dlopen) by the
// first OsmesaRenderer: programs that do not render never load OSMesa and LLVM. It is looked
// for in $EVTRAJ_OSMESA_MODULE (a file), beside the running executable, where the build put it,
// then on the loader's search path. Loading sets LP_NUM_THREADS=0 (llvmpipe draws on the calling
// thread) unless it is set already.
#pragma once

#include <array>
#include <memory>

#include "evtraj/emulator/renderer.h"

namespace evtraj::emulator {

// Thread-safety: each thread needs its own OsmesaRenderer (an OSMesa context is current on one
// thread); constructing several concurrently is safe (the module is loaded once, under a lock).
class OsmesaRenderer : public Renderer {
 public:
  // Loads the module and creates the GL context (throws evtraj::Error if either fails).
  explicit OsmesaRenderer(const scene::SceneModel& scene);
  ~OsmesaRenderer() override;

  int width() const override { return scene_.camera.width_px; }
  int height() const override { return scene_.camera.height_px; }
  const scene::SceneModel& scene() const override { return scene_; }

  // The GL projection matrix (column-major) for the camera's intrinsics: maps the camera's
  // pixel centre (u, v) to GL window coordinates (u + 0.5, height - v - 0.5).
  static std::array<double, 16> ProjectionMatrix(const scene::CameraModel& camera, double near_m,
                                                 double far_m);

  // True when the module has been loaded into this process.
  static bool ModuleLoaded();

 protected:
  void DrawRegion(const scene::SceneSnapshot& snapshot, std::span<float> luminance,
                  const PixelRect& region) override;

 private:
  scene::SceneModel scene_;
  void* context_ = nullptr;
};

}  // namespace evtraj::emulator
