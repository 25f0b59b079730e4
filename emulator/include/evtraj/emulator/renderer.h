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
//
// Between two frames only the pixels a ball or its shadows cover at either pose can change:
// RenderChanged redraws just those (BallFootprint), with the same pixel values as Render.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "evtraj/emulator/region.h"
#include "evtraj/scene/ground_truth.h"
#include "evtraj/scene/scene.h"

namespace evtraj::emulator {
namespace footprint {
class DistortedTiles;
}

// Thread-safety: a renderer holds its frame buffers (and OSMesa its GL context), so one instance
// serves one thread at a time; render in parallel with one renderer per thread (as `emulate
// --threads` does). The scene it was built from must outlive it.
class Renderer {
 public:
  virtual ~Renderer() = default;
  // Writes width*height linear luminances (row-major) of the scene at `snapshot`. The snapshot
  // must hold one pose per ball of the scene. Throws evtraj::Error on a size mismatch.
  void Render(const scene::SceneSnapshot& snapshot, std::span<float> luminance);
  // Brings `luminance`, which holds the frame this renderer last wrote into the same buffer
  // (by Render or RenderChanged), to `snapshot`: redraws only the pixels that can differ (each
  // ball and its shadows at both poses) and returns them, clipped to the image (possibly
  // empty). The first call, or a call with another buffer, draws the whole frame. The pixels
  // equal Render's. Allocates nothing per call. Throws as Render.
  PixelRect RenderChanged(const scene::SceneSnapshot& snapshot, std::span<float> luminance);

  virtual int width() const = 0;
  virtual int height() const = 0;
  virtual const scene::SceneModel& scene() const = 0;

 protected:
  // Draws the pixels inside `region` (non-empty, within the image) of the scene at `snapshot`
  // into the whole-frame `luminance`; the pixels outside are left as they are.
  virtual void DrawRegion(const scene::SceneSnapshot& snapshot, std::span<float> luminance,
                          const PixelRect& region) = 0;
  // The pixels where the ball (centre c, radius r) itself, or its shadows, can be seen (with
  // the footprint's margin; the whole image when that cannot be bounded): a renderer need not
  // test a pixel outside them.
  PixelRect SpherePixels(const Eigen::Vector3d& c, double r);
  PixelRect ShadowPixels(const Eigen::Vector3d& c, double r);

 private:
  void CheckSizes(const scene::SceneSnapshot& snapshot, std::span<float> luminance) const;
  // BallFootprint, and with lens distortion the pixels whose rays can meet the ball's bounds.
  PixelRect Footprint(const Eigen::Vector3d& c, double r);
  // What = -1: the sphere, 0/1: its shadow on the floor/table top, 2: the sphere and both.
  PixelRect Bound(const Eigen::Vector3d& c, double r, int what);
  void Remember(const scene::SceneSnapshot& snapshot, std::span<float> luminance);

  const float* last_buffer_ = nullptr;
  std::vector<Eigen::Vector3d> last_positions_;
  // built by the first Footprint of a distorted camera
  std::shared_ptr<const footprint::DistortedTiles> tiles_;
};

// The pixels a ball (centre c, radius r, metres) and its shadows on the floor and the table top
// can cover in the scene's camera, with a 2 px margin, clipped to the image: the exact image
// bounds of the sphere and of its shadow ellipses, without a shadow that falls off the table top
// or on floor hidden by the table. The whole image when that cannot be bounded (lens distortion,
// a ball near or behind the camera plane); renderers bound distorted cameras themselves.
PixelRect BallFootprint(const scene::SceneModel& scene, const Eigen::Vector3d& c, double r);

enum class RendererKind { kOsmesa, kAnalytic };

// "osmesa" or "analytic"; parsing throws evtraj::Error listing the accepted names.
std::string RendererName(RendererKind kind);
RendererKind ParseRendererName(const std::string& name);

// A renderer for `scene` (copied: the scene is immutable, the renderer precomputes from it).
std::unique_ptr<Renderer> MakeRenderer(RendererKind kind, const scene::SceneModel& scene);

}  // namespace evtraj::emulator
