// The OSMesa drawing code, built as its own module (libevtraj_osmesa.so) and loaded by
// OsmesaRenderer when rendering starts, so that a program not rendering never loads OSMesa and
// LLVM. Links OSMesa only; the entry point is osmesa_module.h's C function.
#include "osmesa_module.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <vector>

#include "evtraj/core/util/error.h"
#include "footprint.h"
#include "shading.h"

namespace evtraj::emulator {
namespace {

constexpr double kNearM = 0.01;
constexpr double kFarM = 1000.0;
// The floor is drawn as a square of this half size around the table.
constexpr double kFloorHalfSizeM = 400.0;
// Sphere tessellations (slices; stacks = slices / 2), the finest first; a ball is drawn with the
// coarsest whose edges are at most kMaxSphereEdgePx long in the image.
constexpr int kSphereSlices[] = {64, 48, 32, 24, 16, 12};
constexpr int kNumSphereLevels = 6;
// Stencil values: which planar receiver is visible at a pixel, +1 once in a ball's shadow.
constexpr GLint kStencilFloor = 1;
constexpr GLint kStencilTop = 3;

// 16-bit colour buffer: 1.4x faster than GL_FLOAT in llvmpipe (bench/micro/emulator_benchmark.cc)
// and its 1/65535 step is far below any contrast threshold; 8 bits would band dark surfaces.
using Pixel = uint16_t;
constexpr GLenum kPixelType = GL_UNSIGNED_SHORT;
constexpr double kPixelMax = 65535.0;

#ifndef GL_RGBA32F_ARB
#define GL_RGBA32F_ARB 0x8814
#endif

}  // namespace

struct Impl {
  scene::SceneModel scene;
  OSMesaContext context = nullptr;
  std::vector<Pixel> buffer;    // RGBA, row 0 at the top
  std::vector<Pixel> readback;  // RGBA of the last region drawn, its bottom row first
  // GL colours clamp at 1: the whole image is drawn scaled by `scale` and divided back
  double scale = 1.0;
  GLuint floor_texture = 0, table_texture = 0;
  // unit spheres as triangle strips, one per stack: positions = normals; level l starts at
  // float sphere_begin[l]
  std::vector<float> sphere;
  int sphere_begin[kNumSphereLevels] = {};
  // the meshes in a GL buffer (client arrays would be copied at every draw)
  GLuint sphere_buffer = 0;
  int width = 0, height = 0;
  double max_sphere_edge_px = 0;
  footprint::View view;

  void MakeCurrent() {
    EVTRAJ_CHECK(OSMesaMakeCurrent(context, buffer.data(), kPixelType, width, height),
                 "OSMesa renderer: OSMesaMakeCurrent failed");
    OSMesaPixelStore(OSMESA_Y_UP, 0);
  }
  GLuint CheckerTexture(const scene::Appearance& a, double* base_albedo);
  void SetMaterial(double albedo);
  void DrawFloor();
  void DrawTableTop();
  void DrawTableSides();
  int SphereLevel(const Eigen::Vector3d& c, double r) const;
  void DrawSphere(int level);
  // The state no frame changes (camera, light, tests), set once: every GL state change is
  // validated again at the next draw.
  void SetFixedState();
  void Draw(const scene::SceneSnapshot& snapshot, const PixelRect& region);
  // False when nothing of `what` (receiver 0 = the floor's shadow, 1 = the table top's, -1 = the
  // sphere) of ball b can fall inside `region`: its pass can be skipped.
  bool Touches(const scene::SceneSnapshot& snapshot, size_t b, int what,
               const PixelRect& region) const;
};

GLuint Impl::CheckerTexture(const scene::Appearance& a, double* base_albedo) {
  // a 2x2 checker repeated every 2 cells; values relative to the brighter cell so they stay <= 1
  const double c = a.checker_size_m > 0 ? a.checker_contrast : 1.0;
  const double hi = std::max(1.0, c);
  *base_albedo = a.albedo * hi;
  const float even = static_cast<float>(1.0 / hi), odd = static_cast<float>(c / hi);
  const float texels[16] = {even, even, even, 1, odd,  odd,  odd,  1,
                            odd,  odd,  odd,  1, even, even, even, 1};
  GLuint id = 0;
  glGenTextures(1, &id);
  glBindTexture(GL_TEXTURE_2D, id);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F_ARB, 2, 2, 0, GL_RGBA, GL_FLOAT, texels);
  return id;
}

void Impl::SetMaterial(double albedo) {
  const float v = static_cast<float>(albedo);
  const float colour[4] = {v, v, v, 1};
  const float black[4] = {0, 0, 0, 1};
  glMaterialfv(GL_FRONT_AND_BACK, GL_AMBIENT, colour);
  glMaterialfv(GL_FRONT_AND_BACK, GL_DIFFUSE, colour);
  glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, black);
  glMaterialfv(GL_FRONT_AND_BACK, GL_EMISSION, black);
}

namespace {

// Texture coordinates are surface coordinates in units of two checker cells.
void Vertex(double x, double y, double z, double s, double t, double cell) {
  const double k = cell > 0 ? 0.5 / cell : 0.0;
  glTexCoord2d(s * k, t * k);
  glVertex3d(x, y, z);
}

}  // namespace

void Impl::DrawFloor() {
  const auto& a = scene.floor.appearance;
  const double cx = scene.table.top_center_m.x(), cy = scene.table.top_center_m.y();
  const double r = kFloorHalfSizeM;
  glBegin(GL_QUADS);
  glNormal3d(0, 0, 1);
  Vertex(cx - r, cy - r, 0, cx - r, cy - r, a.checker_size_m);
  Vertex(cx + r, cy - r, 0, cx + r, cy - r, a.checker_size_m);
  Vertex(cx + r, cy + r, 0, cx + r, cy + r, a.checker_size_m);
  Vertex(cx - r, cy + r, 0, cx - r, cy + r, a.checker_size_m);
  glEnd();
}

void Impl::DrawTableTop() {
  const double s = scene.table.appearance.checker_size_m;
  const Eigen::Vector3d lo = TableMin(scene.table), hi = TableMax(scene.table);
  glBegin(GL_QUADS);
  glNormal3d(0, 0, 1);
  Vertex(lo.x(), lo.y(), hi.z(), lo.x(), lo.y(), s);
  Vertex(hi.x(), lo.y(), hi.z(), hi.x(), lo.y(), s);
  Vertex(hi.x(), hi.y(), hi.z(), hi.x(), hi.y(), s);
  Vertex(lo.x(), hi.y(), hi.z(), lo.x(), hi.y(), s);
  glEnd();
}

void Impl::DrawTableSides() {
  const double s = scene.table.appearance.checker_size_m;
  const Eigen::Vector3d lo = TableMin(scene.table), hi = TableMax(scene.table);
  glBegin(GL_QUADS);
  // -x and +x faces: pattern in (y, z)
  for (double x : {lo.x(), hi.x()}) {
    glNormal3d(x == lo.x() ? -1 : 1, 0, 0);
    Vertex(x, lo.y(), lo.z(), lo.y(), lo.z(), s);
    Vertex(x, hi.y(), lo.z(), hi.y(), lo.z(), s);
    Vertex(x, hi.y(), hi.z(), hi.y(), hi.z(), s);
    Vertex(x, lo.y(), hi.z(), lo.y(), hi.z(), s);
  }
  // -y and +y faces: pattern in (x, z)
  for (double y : {lo.y(), hi.y()}) {
    glNormal3d(0, y == lo.y() ? -1 : 1, 0);
    Vertex(lo.x(), y, lo.z(), lo.x(), lo.z(), s);
    Vertex(hi.x(), y, lo.z(), hi.x(), lo.z(), s);
    Vertex(hi.x(), y, hi.z(), hi.x(), hi.z(), s);
    Vertex(lo.x(), y, hi.z(), lo.x(), hi.z(), s);
  }
  // bottom face: pattern in (x, y)
  glNormal3d(0, 0, -1);
  Vertex(lo.x(), lo.y(), lo.z(), lo.x(), lo.y(), s);
  Vertex(lo.x(), hi.y(), lo.z(), lo.x(), hi.y(), s);
  Vertex(hi.x(), hi.y(), lo.z(), hi.x(), hi.y(), s);
  Vertex(hi.x(), lo.y(), lo.z(), hi.x(), lo.y(), s);
  glEnd();
}

int Impl::SphereLevel(const Eigen::Vector3d& c, double r) const {
  if (max_sphere_edge_px <= 0) return 0;
  const double depth = (scene.camera.T_world_camera.inverse() * c).z();
  if (depth <= 2 * r) return 0;
  // image radius, and the slices that keep edges of the silhouette within the bound
  const double radius_px = std::max(scene.camera.fx_px, scene.camera.fy_px) * r / (depth - r);
  const double slices = 2 * M_PI * radius_px / max_sphere_edge_px;
  int level = 0;
  while (level + 1 < kNumSphereLevels && kSphereSlices[level + 1] >= slices) ++level;
  return level;
}

void Impl::DrawSphere(int level) {
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_NORMAL_ARRAY);
  glBindBuffer(GL_ARRAY_BUFFER, sphere_buffer);
  const auto* mesh = reinterpret_cast<const void*>(sizeof(float) * sphere_begin[level]);
  glVertexPointer(3, GL_FLOAT, 0, mesh);
  glNormalPointer(GL_FLOAT, 0, mesh);
  const int slices = kSphereSlices[level];
  const int per_strip = 2 * (slices + 1);
  for (int k = 0; k < slices / 2; ++k) glDrawArrays(GL_TRIANGLE_STRIP, k * per_strip, per_strip);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  glDisableClientState(GL_NORMAL_ARRAY);
  glDisableClientState(GL_VERTEX_ARRAY);
}

bool Impl::Touches(const scene::SceneSnapshot& snapshot, size_t b, int what,
                   const PixelRect& region) const {
  const Eigen::Vector3d& c = snapshot.balls[b].position_m;
  const double r = scene.balls[b].radius_m;
  footprint::ImageBox box;
  const bool bounded = what < 0 ? view.AddSphere(c, r, &box) : view.AddShadow(c, r, what, &box);
  if (!bounded) return true;
  const PixelRect p = box.Pixels(width, height);
  return !PixelRect{std::max(p.x0, region.x0), std::max(p.y0, region.y0), std::min(p.x1, region.x1),
                    std::min(p.y1, region.y1)}
              .empty();
}

void Impl::SetFixedState() {
  const auto& light = scene.lighting;
  glViewport(0, 0, width, height);
  glMatrixMode(GL_PROJECTION);
  const auto p = osmesa_module::ProjectionMatrix(scene.camera, kNearM, kFarM);
  glLoadMatrixd(p.data());
  glMatrixMode(GL_MODELVIEW);
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
  view.row(1) *= -1;
  view.row(2) *= -1;
  view = view * scene.camera.T_world_camera.inverse().matrix();
  glLoadMatrixd(view.data());

  // lighting: ambient through the light model, the directional light as GL_LIGHT0
  const Eigen::Vector3d l = ToLight(light);
  const float position[4] = {static_cast<float>(l.x()), static_cast<float>(l.y()),
                             static_cast<float>(l.z()), 0};
  const float diffuse = static_cast<float>(scale * light.directional_intensity);
  const float diffuse4[4] = {diffuse, diffuse, diffuse, 1};
  const float zero4[4] = {0, 0, 0, 1};
  const float ambient = static_cast<float>(scale * light.ambient);
  const float ambient4[4] = {ambient, ambient, ambient, 1};
  glEnable(GL_LIGHTING);
  glEnable(GL_LIGHT0);
  glLightfv(GL_LIGHT0, GL_POSITION, position);
  glLightfv(GL_LIGHT0, GL_DIFFUSE, diffuse4);
  glLightfv(GL_LIGHT0, GL_AMBIENT, zero4);
  glLightfv(GL_LIGHT0, GL_SPECULAR, zero4);
  glLightModelfv(GL_LIGHT_MODEL_AMBIENT, ambient4);
  glShadeModel(GL_SMOOTH);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_CULL_FACE);
  glEnable(GL_RESCALE_NORMAL);
  glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
}

void Impl::Draw(const scene::SceneSnapshot& snapshot, const PixelRect& region) {
  // only the region (GL window rows count from the bottom); clears respect the scissor too
  glEnable(GL_SCISSOR_TEST);
  glScissor(region.x0, height - region.y1, region.x1 - region.x0, region.y1 - region.y0);
  glClearColor(0, 0, 0, 1);
  glClearStencil(0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
  glEnable(GL_STENCIL_TEST);
  glStencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);

  double floor_albedo = 0, table_albedo = 0;
  const auto& fa = scene.floor.appearance;
  const auto& ta = scene.table.appearance;
  floor_albedo = fa.albedo * std::max(1.0, fa.checker_size_m > 0 ? fa.checker_contrast : 1.0);
  table_albedo = ta.albedo * std::max(1.0, ta.checker_size_m > 0 ? ta.checker_contrast : 1.0);

  // surfaces, each marking the stencil with what is visible
  glEnable(GL_TEXTURE_2D);
  glBindTexture(GL_TEXTURE_2D, floor_texture);
  SetMaterial(floor_albedo);
  glStencilFunc(GL_ALWAYS, kStencilFloor, 0xff);
  DrawFloor();
  glBindTexture(GL_TEXTURE_2D, table_texture);
  SetMaterial(table_albedo);
  glStencilFunc(GL_ALWAYS, kStencilTop, 0xff);
  DrawTableTop();
  glStencilFunc(GL_ALWAYS, 0, 0xff);
  DrawTableSides();
  glDisable(GL_TEXTURE_2D);
  for (size_t b = 0; b < scene.balls.size(); ++b) {
    if (!Touches(snapshot, b, -1, region)) continue;
    SetMaterial(scene.balls[b].appearance.albedo);
    const Eigen::Vector3d c = snapshot.balls[b].position_m;
    const double r = scene.balls[b].radius_m;
    glPushMatrix();
    glTranslated(c.x(), c.y(), c.z());
    glScaled(r, r, r);
    DrawSphere(SphereLevel(c, r));
    glPopMatrix();
  }

  // shadows: project each ball onto the receiver plane along the light, where that receiver
  // is visible (stencil), then redraw those pixels with ambient light only
  const Eigen::Vector3d dir = scene.lighting.direction.normalized();
  if (dir.z() < -1e-9) {
    const double top_z = scene.table.top_center_m.z();
    for (const auto& [plane_z, id] :
         {std::pair{0.0, kStencilFloor}, std::pair{top_z, kStencilTop}}) {
      // only the balls whose shadow on this receiver can reach the region
      const int receiver = id == kStencilFloor ? 0 : 1;
      bool any = false;
      for (size_t b = 0; b < scene.balls.size() && !any; ++b) {
        any = snapshot.balls[b].position_m.z() > plane_z && Touches(snapshot, b, receiver, region);
      }
      if (!any) continue;
      // the stencil pass needs coverage only: no lighting, and one face of the flattened sphere
      // (its faces towards and away from the light each tile the same shadow polygon, and the
      // first fragment at a pixel moves its stencil off `id`, so the second never counted)
      glDisable(GL_DEPTH_TEST);
      glDisable(GL_LIGHTING);
      glEnable(GL_CULL_FACE);
      glCullFace(GL_BACK);
      glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
      glStencilFunc(GL_EQUAL, id, 0xff);
      glStencilOp(GL_KEEP, GL_KEEP, GL_INCR);
      for (size_t b = 0; b < scene.balls.size(); ++b) {
        const Eigen::Vector3d c = snapshot.balls[b].position_m;
        if (c.z() <= plane_z) continue;
        const double r = scene.balls[b].radius_m;
        // column-major: x' = x - dx/dz (z - h), y' = y - dy/dz (z - h), z' = h
        const double kx = dir.x() / dir.z(), ky = dir.y() / dir.z();
        const double shadow[16] = {
            1, 0, 0, 0, 0, 1, 0, 0, -kx, -ky, 0, 0, kx * plane_z, ky * plane_z, plane_z, 1};
        glPushMatrix();
        glMultMatrixd(shadow);
        glTranslated(c.x(), c.y(), c.z());
        glScaled(r, r, r);
        DrawSphere(SphereLevel(c, r));
        glPopMatrix();
      }
      glDisable(GL_CULL_FACE);
      glEnable(GL_LIGHTING);
      glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
      {
        glStencilFunc(GL_EQUAL, id + 1, 0xff);
        glStencilOp(GL_KEEP, GL_KEEP, GL_KEEP);
        glDisable(GL_LIGHT0);
        glEnable(GL_TEXTURE_2D);
        if (id == kStencilFloor) {
          glBindTexture(GL_TEXTURE_2D, floor_texture);
          SetMaterial(floor_albedo);
          DrawFloor();
        } else {
          glBindTexture(GL_TEXTURE_2D, table_texture);
          SetMaterial(table_albedo);
          DrawTableTop();
        }
        glDisable(GL_TEXTURE_2D);
        glEnable(GL_LIGHT0);
      }
      glEnable(GL_DEPTH_TEST);
    }
  }
  glDisable(GL_STENCIL_TEST);
  glDisable(GL_SCISSOR_TEST);
  // read back only the region (glFinish would copy the whole colour buffer to `buffer`)
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(region.x0, height - region.y1, region.x1 - region.x0, region.y1 - region.y0, GL_RGBA,
               kPixelType, readback.data());
}

namespace {
// OSMesa's context creation is not documented as thread-safe.
std::mutex& ContextMutex() {
  static std::mutex m;
  return m;
}

void Create(Impl& s, const scene::SceneModel& scene, double max_sphere_edge_px) {
  s.scene = scene;
  s.max_sphere_edge_px = max_sphere_edge_px;
  s.view = footprint::View::Of(s.scene);
  const auto& cam = scene.camera;
  s.width = cam.width_px;
  s.height = cam.height_px;
  s.buffer.assign(static_cast<size_t>(s.width) * s.height * 4, 0);
  s.readback.assign(s.buffer.size(), 0);
  // brightest possible surface value must stay <= 1 in GL colours
  double brightest = 0;
  auto consider = [&](const scene::Appearance& a) {
    const double c = a.checker_size_m > 0 ? std::max(1.0, a.checker_contrast) : 1.0;
    brightest = std::max(brightest, a.albedo * c);
  };
  consider(scene.floor.appearance);
  consider(scene.table.appearance);
  for (const auto& b : scene.balls) consider(b.appearance);
  const double light_sum = scene.lighting.ambient + scene.lighting.directional_intensity;
  s.scale = 1.0 / std::max(1.0, brightest * light_sum);

  {
    std::lock_guard lock(ContextMutex());
    s.context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  }
  EVTRAJ_CHECK(s.context != nullptr, "OSMesa renderer: OSMesaCreateContextExt failed");
  s.MakeCurrent();
  double unused = 0;
  s.floor_texture = s.CheckerTexture(scene.floor.appearance, &unused);
  s.table_texture = s.CheckerTexture(scene.table.appearance, &unused);

  // unit sphere meshes
  for (int level = 0; level < kNumSphereLevels; ++level) {
    s.sphere_begin[level] = static_cast<int>(s.sphere.size());
    const int slices = kSphereSlices[level], stacks = slices / 2;
    for (int k = 0; k < stacks; ++k) {
      const double th0 = M_PI * k / stacks, th1 = M_PI * (k + 1) / stacks;
      for (int j = 0; j <= slices; ++j) {
        const double ph = 2 * M_PI * j / slices;
        for (double th : {th0, th1}) {
          s.sphere.push_back(static_cast<float>(std::sin(th) * std::cos(ph)));
          s.sphere.push_back(static_cast<float>(std::sin(th) * std::sin(ph)));
          s.sphere.push_back(static_cast<float>(std::cos(th)));
        }
      }
    }
  }
  s.SetFixedState();
  glGenBuffers(1, &s.sphere_buffer);
  glBindBuffer(GL_ARRAY_BUFFER, s.sphere_buffer);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(s.sphere.size() * sizeof(float)),
               s.sphere.data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  EVTRAJ_CHECK(glGetError() == GL_NO_ERROR, "OSMesa renderer: cannot create the sphere buffer");
}

void* ModuleCreate(const scene::SceneModel* scene, double max_sphere_edge_px, std::string* error) {
  auto impl = std::make_unique<Impl>();
  try {
    Create(*impl, *scene, max_sphere_edge_px);
  } catch (const std::exception& e) {
    *error = e.what();
    if (impl->context) {
      std::lock_guard lock(ContextMutex());
      OSMesaDestroyContext(impl->context);
    }
    return nullptr;
  }
  return impl.release();
}

void ModuleDestroy(void* context) {
  auto* s = static_cast<Impl*>(context);
  if (s == nullptr) return;
  if (s->context) {
    std::lock_guard lock(ContextMutex());
    OSMesaDestroyContext(s->context);
  }
  delete s;
}

bool ModuleDraw(void* context, const scene::SceneSnapshot* snapshot, const PixelRect* region,
                float* luminance, std::string* error) {
  Impl& s = *static_cast<Impl*>(context);
  try {
    if (OSMesaGetCurrentContext() != s.context) s.MakeCurrent();
    s.Draw(*snapshot, *region);
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
  const float back = static_cast<float>(s.scene.lighting.exposure / s.scale / kPixelMax);
  const int rw = region->x1 - region->x0;
  for (int y = region->y0; y < region->y1; ++y) {
    const size_t row = static_cast<size_t>(y) * s.width;
    const Pixel* src = s.readback.data() + 4 * static_cast<size_t>(region->y1 - 1 - y) * rw;
    for (int x = 0; x < rw; ++x) luminance[row + region->x0 + x] = src[4 * x] * back;
  }
  return true;
}

constexpr osmesa_module::Api kApi = {osmesa_module::kAbiVersion, &ModuleCreate, &ModuleDestroy,
                                     &ModuleDraw};

}  // namespace

}  // namespace evtraj::emulator

extern "C" __attribute__((visibility("default"))) const evtraj::emulator::osmesa_module::Api*
evtraj_osmesa_module_api() {
  return &evtraj::emulator::kApi;
}
