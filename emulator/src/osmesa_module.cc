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
#include <string>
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

// 16-bit colour buffer: 1.4x faster than GL_FLOAT in llvmpipe (bench/micro/emulator_benchmark.cc)
// and its 1/65535 step is far below any contrast threshold; 8 bits would band dark surfaces.
using Pixel = uint16_t;
constexpr GLenum kPixelType = GL_UNSIGNED_SHORT;
constexpr double kPixelMax = 65535.0;

#ifndef GL_RGBA32F_ARB
#define GL_RGBA32F_ARB 0x8814
#endif

// GLSL 1.20 (llvmpipe's compatibility context). Every fragment shader casts its pixel's ray as
// the analytic renderer does: through the pixel centre (u, v) = (x - 0.5, H - y - 0.5) of
// gl_FragCoord, camera frame (x right, y down, z forward).
constexpr const char* kRayGlsl = R"(#version 120
uniform vec4 intrinsics;  // fx, fy, cx, cy (px)
uniform float height_px;
vec3 CameraRay() {
  return vec3((gl_FragCoord.x - 0.5 - intrinsics.z) / intrinsics.x,
              (height_px - gl_FragCoord.y - 0.5 - intrinsics.w) / intrinsics.y, 1.0);
}
)";

// The floor or the table top: the plane z = plane_z where the pixel's ray meets it, its checker
// cell, and whether the ray from that point towards the light meets a ball whose centre is above
// the plane (shading.h's InBallShadow). Drawn as the receiver's quad, so depth and occlusion are
// the quad's.
constexpr const char* kReceiverGlsl = R"(
uniform mat3 world_from_camera;
uniform vec3 eye;
uniform float plane_z;
uniform vec3 to_light;
uniform float cell_m;   // checker cell size, 0 = uniform
uniform vec2 lit;       // scaled luminance of an even, odd cell in light
uniform vec2 shadowed;  // ... and in shadow
uniform vec4 balls[BALL_SLOTS];  // world centre, radius; NUM_BALLS used
void main() {
  vec3 d = world_from_camera * CameraRay();
  vec3 p = eye + d * ((plane_z - eye.z) / d.z);
  bool odd = cell_m > 0.0 && mod(floor(p.x / cell_m) + floor(p.y / cell_m), 2.0) != 0.0;
  bool shadow = false;
  for (int i = 0; i < NUM_BALLS; ++i) {
    vec3 w = balls[i].xyz - p;
    float along = dot(w, to_light);
    shadow = shadow || (balls[i].z > plane_z && along > 0.0 &&
                        dot(w, w) - along * along < balls[i].w * balls[i].w);
  }
  vec2 v = shadow ? shadowed : lit;
  float c = odd ? v.y : v.x;
  gl_FragColor = vec4(c, c, c, 1.0);
}
)";

// A ball, drawn as a quad over its image bound: the nearest intersection of the pixel's ray with
// the sphere (discarded on a miss), Lambert-shaded, at its exact depth.
constexpr const char* kBallGlsl = R"(
uniform vec4 sphere;    // camera-frame centre, radius
uniform vec3 to_light;  // camera frame
uniform vec2 shade;     // scaled ambient and directional luminance
uniform vec2 depth_ab;  // window depth = a + b / z
void main() {
  vec3 d = normalize(CameraRay());
  // the squared half chord from the ray's distance to the centre: no cancellation near the rim
  float along = dot(sphere.xyz, d);
  vec3 off_ray = sphere.xyz - along * d;
  float disc = sphere.w * sphere.w - dot(off_ray, off_ray);
  if (disc < 0.0) discard;
  float t = along - sqrt(disc);
  if (t <= 0.0) discard;
  vec3 p = t * d;
  vec3 n = (p - sphere.xyz) / sphere.w;
  float c = shade.x + shade.y * max(0.0, dot(n, to_light));
  gl_FragColor = vec4(c, c, c, 1.0);
  gl_FragDepth = depth_ab.x + depth_ab.y / p.z;
}
)";

constexpr const char* kTransformGlsl = R"(#version 120
void main() { gl_Position = ftransform(); }
)";
constexpr const char* kPassThroughGlsl = R"(#version 120
void main() { gl_Position = gl_Vertex; }
)";

// Fails with the info log when `id`'s `status` (compile or link) is not GL_TRUE.
template <typename GetIv, typename GetLog>
void CheckStatus(GLuint id, GLenum status, GetIv get_iv, GetLog get_log, const char* what) {
  GLint ok = 0;
  get_iv(id, status, &ok);
  if (ok) return;
  char log[2048] = {};
  get_log(id, sizeof log, nullptr, log);
  Fail("OSMesa renderer: GLSL ", what, " failed (GL ",
       reinterpret_cast<const char*>(glGetString(GL_VERSION)), "): ", log);
}

GLuint CompileShader(GLenum type, const std::vector<const char*>& sources) {
  const GLuint id = glCreateShader(type);
  glShaderSource(id, static_cast<GLsizei>(sources.size()), sources.data(), nullptr);
  glCompileShader(id);
  CheckStatus(id, GL_COMPILE_STATUS, glGetShaderiv, glGetShaderInfoLog, "compilation");
  return id;
}

GLuint LinkProgram(const char* vertex, const std::vector<const char*>& fragment) {
  const GLuint id = glCreateProgram();
  glAttachShader(id, CompileShader(GL_VERTEX_SHADER, {vertex}));
  glAttachShader(id, CompileShader(GL_FRAGMENT_SHADER, fragment));
  glLinkProgram(id);
  CheckStatus(id, GL_LINK_STATUS, glGetProgramiv, glGetProgramInfoLog, "link");
  return id;
}

GLint Uniform(GLuint program, const char* name) {
  const GLint at = glGetUniformLocation(program, name);
  EVTRAJ_CHECK(at >= 0, "OSMesa renderer: shader has no uniform ", name);
  return at;
}

}  // namespace

struct Impl {
  scene::SceneModel scene;
  OSMesaContext context = nullptr;
  std::vector<Pixel> buffer;    // RGBA, row 0 at the top
  std::vector<Pixel> readback;  // RGBA of the last region drawn, its bottom row first
  // GL colours clamp at 1: the whole image is drawn scaled by `scale` and divided back
  double scale = 1.0;
  GLuint table_texture = 0;  // the table's sides (fixed-function)
  // shader programs, and the uniforms a frame sets: the balls of each receiver, one ball's sphere
  GLuint floor_program = 0, top_program = 0, ball_program = 0;
  GLint floor_balls = -1, top_balls = -1, ball_sphere = -1;
  std::vector<float> ball_uniforms;  // (centre, radius) per ball, world frame
  int width = 0, height = 0;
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
  // The programs, with the uniforms no frame changes.
  void CreatePrograms();
  void SetRayUniforms(GLuint program);
  GLuint ReceiverProgram(const scene::Appearance& a, double plane_z, const char* num_balls);
  // The ball's quad: its image bound, clipped to the image (empty when it cannot be seen).
  PixelRect SphereRect(const Eigen::Vector3d& c, double r) const;
  void DrawBall(const Eigen::Vector3d& c, double r, double albedo, const PixelRect& rect);
  // The state no frame changes (camera, light, tests), set once: every GL state change is
  // validated again at the next draw.
  void SetFixedState();
  void Draw(const scene::SceneSnapshot& snapshot, const PixelRect& region);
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
  const double cx = scene.table.top_center_m.x(), cy = scene.table.top_center_m.y();
  const double r = kFloorHalfSizeM;
  glBegin(GL_QUADS);
  glVertex3d(cx - r, cy - r, 0);
  glVertex3d(cx + r, cy - r, 0);
  glVertex3d(cx + r, cy + r, 0);
  glVertex3d(cx - r, cy + r, 0);
  glEnd();
}

void Impl::DrawTableTop() {
  const Eigen::Vector3d lo = TableMin(scene.table), hi = TableMax(scene.table);
  glBegin(GL_QUADS);
  glVertex3d(lo.x(), lo.y(), hi.z());
  glVertex3d(hi.x(), lo.y(), hi.z());
  glVertex3d(hi.x(), hi.y(), hi.z());
  glVertex3d(lo.x(), hi.y(), hi.z());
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

void Impl::SetRayUniforms(GLuint program) {
  const auto& cam = scene.camera;
  glUseProgram(program);
  glUniform4f(Uniform(program, "intrinsics"), static_cast<float>(cam.fx_px),
              static_cast<float>(cam.fy_px), static_cast<float>(cam.cx_px),
              static_cast<float>(cam.cy_px));
  glUniform1f(Uniform(program, "height_px"), static_cast<float>(height));
}

GLuint Impl::ReceiverProgram(const scene::Appearance& a, double plane_z, const char* num_balls) {
  const GLuint p = LinkProgram(kTransformGlsl, {kRayGlsl, num_balls, kReceiverGlsl});
  SetRayUniforms(p);
  const auto& light = scene.lighting;
  const Eigen::Matrix3f R = scene.camera.T_world_camera.linear().cast<float>();
  glUniformMatrix3fv(Uniform(p, "world_from_camera"), 1, GL_FALSE, R.data());
  const Eigen::Vector3f eye = view.eye.cast<float>();
  glUniform3fv(Uniform(p, "eye"), 1, eye.data());
  glUniform1f(Uniform(p, "plane_z"), static_cast<float>(plane_z));
  const Eigen::Vector3f l = ToLight(light).cast<float>();
  glUniform3fv(Uniform(p, "to_light"), 1, l.data());
  // the analytic renderer's values (shading.h's CheckerFactor), scaled
  const bool checker = a.checker_size_m > 0;
  glUniform1f(Uniform(p, "cell_m"), checker ? static_cast<float>(a.checker_size_m) : 0.f);
  const double odd = checker ? a.checker_contrast : 1.0;
  const double in_light =
      light.ambient + light.directional_intensity * std::max(0.0, -view.light_dir.z());
  const double k = scale * a.albedo;
  glUniform2f(Uniform(p, "lit"), static_cast<float>(k * in_light),
              static_cast<float>(k * odd * in_light));
  glUniform2f(Uniform(p, "shadowed"), static_cast<float>(k * light.ambient),
              static_cast<float>(k * odd * light.ambient));
  return p;
}

void Impl::CreatePrograms() {
  const size_t n = scene.balls.size();
  const std::string num_balls = "#define NUM_BALLS " + std::to_string(n) + "\n#define BALL_SLOTS " +
                                std::to_string(std::max<size_t>(1, n)) + "\n";
  floor_program = ReceiverProgram(scene.floor.appearance, 0.0, num_balls.c_str());
  floor_balls = Uniform(floor_program, "balls[0]");
  top_program =
      ReceiverProgram(scene.table.appearance, scene.table.top_center_m.z(), num_balls.c_str());
  top_balls = Uniform(top_program, "balls[0]");

  ball_program = LinkProgram(kPassThroughGlsl, {kRayGlsl, kBallGlsl});
  SetRayUniforms(ball_program);
  ball_sphere = Uniform(ball_program, "sphere");
  const Eigen::Vector3f l = (view.T_camera_world.linear() * ToLight(scene.lighting)).cast<float>();
  glUniform3fv(Uniform(ball_program, "to_light"), 1, l.data());
  // window depth of camera depth z: (1 + z_ndc) / 2 with the projection's depth row
  const auto m = osmesa_module::ProjectionMatrix(scene.camera, kNearM, kFarM);
  glUniform2f(Uniform(ball_program, "depth_ab"), static_cast<float>(0.5 * (1 - m[10])),
              static_cast<float>(0.5 * m[14]));
  glUseProgram(0);
  ball_uniforms.assign(4 * std::max<size_t>(1, scene.balls.size()), 0.f);
}

PixelRect Impl::SphereRect(const Eigen::Vector3d& c, double r) const {
  footprint::ImageBox box;
  if (!view.AddSphere(c, r, &box)) return {0, 0, width, height};
  return box.Pixels(width, height);
}

void Impl::DrawBall(const Eigen::Vector3d& c, double r, double albedo, const PixelRect& rect) {
  const auto& light = scene.lighting;
  const Eigen::Vector3f q = (view.T_camera_world * c).cast<float>();
  glUniform4f(ball_sphere, q.x(), q.y(), q.z(), static_cast<float>(r));
  glUniform2f(Uniform(ball_program, "shade"), static_cast<float>(scale * albedo * light.ambient),
              static_cast<float>(scale * albedo * light.directional_intensity));
  // the rectangle's pixels in normalised device coordinates (GL rows count from the bottom)
  const double x0 = 2.0 * rect.x0 / width - 1, x1 = 2.0 * rect.x1 / width - 1;
  const double y0 = 1 - 2.0 * rect.y1 / height, y1 = 1 - 2.0 * rect.y0 / height;
  glBegin(GL_QUADS);
  glVertex2d(x0, y0);
  glVertex2d(x1, y0);
  glVertex2d(x1, y1);
  glVertex2d(x0, y1);
  glEnd();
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

  // the table's sides (fixed-function): ambient through the light model, the directional light
  // as GL_LIGHT0, the checker as a texture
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
  double table_albedo = 0;
  table_texture = CheckerTexture(scene.table.appearance, &table_albedo);
  SetMaterial(table_albedo);
  glEnable(GL_TEXTURE_2D);
  glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_CULL_FACE);
  glClearColor(0, 0, 0, 1);
  glEnable(GL_SCISSOR_TEST);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
}

void Impl::Draw(const scene::SceneSnapshot& snapshot, const PixelRect& region) {
  // only the region (GL window rows count from the bottom); clears respect the scissor too
  glScissor(region.x0, height - region.y1, region.x1 - region.x0, region.y1 - region.y0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

  // the receivers, with the shadows of this frame's balls
  for (size_t b = 0; b < scene.balls.size(); ++b) {
    const Eigen::Vector3f c = snapshot.balls[b].position_m.cast<float>();
    std::copy_n(c.data(), 3, &ball_uniforms[4 * b]);
    ball_uniforms[4 * b + 3] = static_cast<float>(scene.balls[b].radius_m);
  }
  const auto n = static_cast<GLsizei>(scene.balls.size());
  // the table first: the depth test then rejects the floor it hides before shading it
  glUseProgram(top_program);
  if (n > 0) glUniform4fv(top_balls, n, ball_uniforms.data());
  DrawTableTop();
  glUseProgram(0);
  DrawTableSides();
  glUseProgram(floor_program);
  if (n > 0) glUniform4fv(floor_balls, n, ball_uniforms.data());
  DrawFloor();

  // the balls whose image meets the region
  glUseProgram(ball_program);
  for (size_t b = 0; b < scene.balls.size(); ++b) {
    const PixelRect rect = SphereRect(snapshot.balls[b].position_m, scene.balls[b].radius_m);
    const PixelRect part{std::max(rect.x0, region.x0), std::max(rect.y0, region.y0),
                         std::min(rect.x1, region.x1), std::min(rect.y1, region.y1)};
    if (part.empty()) continue;
    DrawBall(snapshot.balls[b].position_m, scene.balls[b].radius_m,
             scene.balls[b].appearance.albedo, rect);
  }
  glUseProgram(0);
  // read back only the region (glFinish would copy the whole colour buffer to `buffer`)
  glReadPixels(region.x0, height - region.y1, region.x1 - region.x0, region.y1 - region.y0, GL_RGBA,
               kPixelType, readback.data());
}

namespace {
// OSMesa's context creation is not documented as thread-safe.
std::mutex& ContextMutex() {
  static std::mutex m;
  return m;
}

void Create(Impl& s, const scene::SceneModel& scene) {
  s.scene = scene;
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
    s.context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  }
  EVTRAJ_CHECK(s.context != nullptr, "OSMesa renderer: OSMesaCreateContextExt failed");
  s.MakeCurrent();
  s.SetFixedState();
  s.CreatePrograms();
  EVTRAJ_CHECK(glGetError() == GL_NO_ERROR, "OSMesa renderer: cannot set up the GL state");
}

void* ModuleCreate(const scene::SceneModel* scene, std::string* error) {
  auto impl = std::make_unique<Impl>();
  try {
    Create(*impl, *scene);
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
