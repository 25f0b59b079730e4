// Renderers: linear luminance images of a scene at one instant, from the scene's camera.
//
// Both renderers draw the same world by the same rules, so the analytic one is the oracle of
// the OSMesa one (tests/emulator/renderer_test.cc states the tolerance):
//   - surfaces: the floor (plane z = 0), the table (a box), the balls (spheres); the background
//     (no surface) is 0;
//   - Lambertian shading: exposure * albedo * (ambient + directional * max(0, n . l)), with the
//     checker pattern of each Appearance on the floor and the table (balls are uniform);
//   - shadows: a point of the floor or of the table top is in shadow (ambient only) when the ray
//     from it towards the light meets a ball whose centre is above that plane;
//   - one sample at each pixel centre (no anti-aliasing), pixel centres at integer image
//     coordinates, row 0 at the top.
#pragma once

#include <memory>
#include <span>
#include <string>

#include "evtraj/scene/ground_truth.h"
#include "evtraj/scene/scene.h"

namespace evtraj::emulator {

class Renderer {
 public:
  virtual ~Renderer() = default;
  // Writes width*height linear luminances (row-major) of the scene at `snapshot`. The snapshot
  // must hold one pose per ball of the scene. Throws evtraj::Error on a size mismatch.
  virtual void Render(const scene::SceneSnapshot& snapshot, std::span<float> luminance) = 0;
  virtual int width() const = 0;
  virtual int height() const = 0;
};

enum class RendererKind { kOsmesa, kAnalytic };

// "osmesa" or "analytic"; parsing throws evtraj::Error listing the accepted names.
std::string RendererName(RendererKind kind);
RendererKind ParseRendererName(const std::string& name);

// A renderer for `scene` (copied: the scene is immutable, the renderer precomputes from it).
std::unique_ptr<Renderer> MakeRenderer(RendererKind kind, const scene::SceneModel& scene);

}  // namespace evtraj::emulator
