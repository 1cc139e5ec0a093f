// EGL backend: the splatting of spec §1.5 in an OpenGL 4.5 core-profile context without a
// window (architecture.md §4). It makes the images of the CPU splatter (projector_cpu.cpp):
//
// - Each surfel is one instance of a 4-vertex triangle strip. The vertex shader culls it like
//   surfel_culled() and otherwise places the quad on the pixel edges of the CPU's footprint
//   (the pixels whose centres lie in the square of side 2 r f / z, step 2), so the rasteriser
//   visits exactly the CPU's candidate pixels.
// - The fragment shader repeats the CPU's ray-disc test for the pixel-centre ray (step 3) with
//   the CPU's float operations in the CPU's order, so q_z comes out the same.
// - Step 4 with the CPU's tie rule: a pixel shows, among the surfels within a relative
//   kDepthTieTolerance of its nearest q_z, the lowest index. Two passes per view: pass 0 keeps
//   the nearest q_z with GL_LESS in a 32-bit float depth buffer; pass 1 lets only the surfels
//   within the tolerance of it through, and a constant fragment depth with GL_LESS keeps the
//   first of them drawn, which is the lowest index (instances go in index order and GL keeps
//   primitive order). Pass 1 writes the index (R32I) and q_z itself (R32F). Depths are scaled
//   by 2^-e into [0, 1) for the depth buffer: exact, so no precision is lost to a near/far map.
// - Every view of a call is one layer of two 2D array textures; the cloud is uploaded once per
//   call and the layers are read back once at the end (in chunks when they would need more than
//   kMaxTargetBytes). Mask and label planes are filled from the index plane on the host.
//
// Image row r is framebuffer row r (window y = r), so the read-back rows need no flip. Every GL
// entry point is loaded with eglGetProcAddress (EglContext::proc_address, egl_context.hpp):
// nothing links against libGL symbols. The context, its platform and display are egl_context's.
#include <GL/glcorearb.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "partgrasp/engine/egl_context.hpp"
#include "partgrasp/engine/egl_info.hpp"
#include "partgrasp/engine/error.hpp"
#include "projector_backends.hpp"

namespace partgrasp {
namespace detail {
namespace {

// Output layers of one chunk of views stay below this (index + depth planes together).
constexpr std::size_t kMaxTargetBytes = std::size_t(256) << 20;
// kDepthTieTolerance (projector_backends.hpp), shared with the other backends: surfels whose depths
// differ by less count as tied and the lower index is shown, so coplanar overlapping discs,
// whose depths differ only by float rounding, show the same surfel on every backend.
constexpr float kDepthNear = 1.f + kDepthTieTolerance;
// The reference's grazing-ray rejection, as in projector_cpu.cpp: a pixel whose ray meets the
// disc at |cos| < 0.05 is not covered (spec §1.5 step 3).
constexpr float kMinRayCos = 0.05f;

// ---------------------------------------------------------------------------------------------
// EGL errors and extension strings

std::string hex(unsigned value) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%04X", value);
  return buf;
}

// ---------------------------------------------------------------------------------------------
// The OpenGL entry points this backend uses, loaded with eglGetProcAddress.

#define PARTGRASP_GL_FUNCTIONS(X)                              \
  X(PFNGLGETSTRINGPROC, GetString)                             \
  X(PFNGLGETINTEGERVPROC, GetIntegerv)                         \
  X(PFNGLGETERRORPROC, GetError)                               \
  X(PFNGLCREATESHADERPROC, CreateShader)                       \
  X(PFNGLSHADERSOURCEPROC, ShaderSource)                       \
  X(PFNGLCOMPILESHADERPROC, CompileShader)                     \
  X(PFNGLGETSHADERIVPROC, GetShaderiv)                         \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)               \
  X(PFNGLDELETESHADERPROC, DeleteShader)                       \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram)                     \
  X(PFNGLATTACHSHADERPROC, AttachShader)                       \
  X(PFNGLLINKPROGRAMPROC, LinkProgram)                         \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                       \
  X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)             \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                     \
  X(PFNGLUSEPROGRAMPROC, UseProgram)                           \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)           \
  X(PFNGLUNIFORM1IPROC, Uniform1i)                             \
  X(PFNGLUNIFORM1FPROC, Uniform1f)                             \
  X(PFNGLUNIFORM2FPROC, Uniform2f)                             \
  X(PFNGLUNIFORM2IPROC, Uniform2i)                             \
  X(PFNGLUNIFORM3FPROC, Uniform3f)                             \
  X(PFNGLUNIFORMMATRIX3FVPROC, UniformMatrix3fv)               \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                 \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                 \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)           \
  X(PFNGLGENBUFFERSPROC, GenBuffers)                           \
  X(PFNGLBINDBUFFERPROC, BindBuffer)                           \
  X(PFNGLBUFFERDATAPROC, BufferData)                           \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                     \
  X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer)         \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray) \
  X(PFNGLVERTEXATTRIBDIVISORPROC, VertexAttribDivisor)         \
  X(PFNGLGENTEXTURESPROC, GenTextures)                         \
  X(PFNGLBINDTEXTUREPROC, BindTexture)                         \
  X(PFNGLTEXSTORAGE3DPROC, TexStorage3D)                       \
  X(PFNGLTEXSTORAGE2DPROC, TexStorage2D)                       \
  X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                     \
  X(PFNGLFRAMEBUFFERTEXTUREPROC, FramebufferTexture)           \
  X(PFNGLTEXPARAMETERIPROC, TexParameteri)                     \
  X(PFNGLDELETETEXTURESPROC, DeleteTextures)                   \
  X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                 \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                 \
  X(PFNGLFRAMEBUFFERTEXTURELAYERPROC, FramebufferTextureLayer) \
  X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)   \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)           \
  X(PFNGLDRAWBUFFERSPROC, DrawBuffers)                         \
  X(PFNGLVIEWPORTPROC, Viewport)                               \
  X(PFNGLENABLEPROC, Enable)                                   \
  X(PFNGLDISABLEPROC, Disable)                                 \
  X(PFNGLDEPTHFUNCPROC, DepthFunc)                             \
  X(PFNGLDEPTHMASKPROC, DepthMask)                             \
  X(PFNGLCLEARBUFFERIVPROC, ClearBufferiv)                     \
  X(PFNGLCLEARBUFFERFVPROC, ClearBufferfv)                     \
  X(PFNGLDRAWARRAYSINSTANCEDPROC, DrawArraysInstanced)         \
  X(PFNGLPIXELSTOREIPROC, PixelStorei)                         \
  X(PFNGLGETTEXTURESUBIMAGEPROC, GetTextureSubImage)

struct GlApi {
#define PARTGRASP_GL_MEMBER(type, name) type name = nullptr;
  PARTGRASP_GL_FUNCTIONS(PARTGRASP_GL_MEMBER)
#undef PARTGRASP_GL_MEMBER

  void load(const EglContext& context) {
#define PARTGRASP_GL_LOAD(type, name)                              \
  name = reinterpret_cast<type>(context.proc_address("gl" #name)); \
  if (!name) throw Unavailable("egl: eglGetProcAddress(\"gl" #name "\") returned null");
    PARTGRASP_GL_FUNCTIONS(PARTGRASP_GL_LOAD)
#undef PARTGRASP_GL_LOAD
  }

  // Throws Unavailable naming `step` if GL recorded an error since the last check.
  void check(const char* step) const {
    const GLenum error = GetError();
    if (error == GL_NO_ERROR) return;
    while (GetError() != GL_NO_ERROR) {
    }
    const char* name = error == GL_OUT_OF_MEMORY       ? " GL_OUT_OF_MEMORY"
                       : error == GL_INVALID_VALUE     ? " GL_INVALID_VALUE"
                       : error == GL_INVALID_OPERATION ? " GL_INVALID_OPERATION"
                       : error == GL_INVALID_ENUM      ? " GL_INVALID_ENUM"
                       : error == GL_INVALID_FRAMEBUFFER_OPERATION
                           ? " GL_INVALID_FRAMEBUFFER_OPERATION"
                           : "";
    throw Unavailable(std::string("egl: GL error ") + hex(error) + name + " after " + step);
  }
};

#undef PARTGRASP_GL_FUNCTIONS

// ---------------------------------------------------------------------------------------------
// Shaders. The arithmetic is written out in the CPU splatter's order and marked `precise`, so
// the compiler neither fuses nor reorders it and each value is rounded where the CPU rounds it
// (bit for bit on llvmpipe). GPUs whose division is off by an ulp change q_z by far less than
// the tie tolerance, so they still show the same surfels.

constexpr const char* kVertexShader = R"glsl(#version 450 core
layout(location = 0) in vec3 a_position_W;
layout(location = 1) in vec3 a_normal_W;
layout(location = 2) in float a_radius;

uniform mat3 u_R_CW;
uniform vec3 u_t_CW;
uniform vec2 u_f;             // fx, fy
uniform vec2 u_c;             // cx, cy
uniform ivec2 u_size;         // width, height
uniform float u_radius_scale;
uniform vec2 u_clip;          // near, far (finite)
uniform int u_back_face_culling;

flat out vec3 v_p_C;
flat out vec3 v_n_C;
flat out float v_pn;
flat out float v_n2;
flat out float v_r2;
flat out int v_index;

// R a (+ t), each row summed left to right. GLSL matrices are indexed [column][row].
vec3 rotate(mat3 R, vec3 a) {
  precise float x = R[0][0] * a.x + R[1][0] * a.y + R[2][0] * a.z;
  precise float y = R[0][1] * a.x + R[1][1] * a.y + R[2][1] * a.z;
  precise float z = R[0][2] * a.x + R[1][2] * a.y + R[2][2] * a.z;
  return vec3(x, y, z);
}
vec3 transform(mat3 R, vec3 t, vec3 a) {
  precise float x = R[0][0] * a.x + R[1][0] * a.y + R[2][0] * a.z + t.x;
  precise float y = R[0][1] * a.x + R[1][1] * a.y + R[2][1] * a.z + t.y;
  precise float z = R[0][2] * a.x + R[1][2] * a.y + R[2][2] * a.z + t.z;
  return vec3(x, y, z);
}

void main() {
  v_index = gl_InstanceID;
  // Culled surfels put all four corners outside the clip volume: nothing is rasterised.
  gl_Position = vec4(2.0, 2.0, 2.0, 1.0);

  vec3 p = transform(u_R_CW, u_t_CW, a_position_W);
  vec3 n = rotate(u_R_CW, a_normal_W);
  // surfel_culled(), spec §1.5 step 1 in the clean normalised form (Q4), and the Q4 clips.
  if (!(p.z > 0.0)) return;
  if (p.z < u_clip.x || p.z > u_clip.y) return;
  if (any(isnan(n)) || any(isinf(n))) return;
  precise float cos_view = dot(n, p) / (length(n) * length(p));
  if (u_back_face_culling != 0) {
    if (-cos_view <= 0.01) return;
  } else if (abs(cos_view) <= 0.01) {
    return;
  }

  // Step 2: the pixels whose centres lie in the square of side 2 r f / z, as the CPU counts.
  precise float r = a_radius * u_radius_scale;
  precise float inv_z = 1.0 / p.z;
  precise float u0 = u_f.x * p.x * inv_z + u_c.x;
  precise float w0 = u_f.y * p.y * inv_z + u_c.y;
  precise float hx = r * u_f.x * inv_z;
  precise float hy = r * u_f.y * inv_z;
  precise float c_lo = max(0.0, ceil(u0 - hx - 0.5));
  precise float c_hi = min(float(u_size.x - 1), floor(u0 + hx - 0.5));
  precise float r_lo = max(0.0, ceil(w0 - hy - 0.5));
  precise float r_hi = min(float(u_size.y - 1), floor(w0 + hy - 0.5));
  if (!(c_lo <= c_hi) || !(r_lo <= r_hi)) return;

  // Triangle-strip corners on pixel edges: the centres c + 0.5 of exactly the pixels
  // c_lo..c_hi (and rows r_lo..r_hi) lie inside. Window y is the image row (no flip).
  float x = (gl_VertexID & 1) != 0 ? c_hi + 1.0 : c_lo;
  float y = (gl_VertexID & 2) != 0 ? r_hi + 1.0 : r_lo;
  gl_Position = vec4(2.0 * x / float(u_size.x) - 1.0, 2.0 * y / float(u_size.y) - 1.0, 0.0, 1.0);
  precise float pn = p.x * n.x + p.y * n.y + p.z * n.z;
  precise float n2 = n.x * n.x + n.y * n.y + n.z * n.z;
  precise float r2 = r * r;
  v_p_C = p;
  v_n_C = n;
  v_pn = pn;
  v_n2 = n2;
  v_r2 = r2;
}
)glsl";

constexpr const char* kFragmentShader = R"glsl(#version 450 core
flat in vec3 v_p_C;
flat in vec3 v_n_C;
flat in float v_pn;
flat in float v_n2;
flat in float v_r2;
flat in int v_index;

uniform vec2 u_c;
uniform vec2 u_inv_f;
uniform float u_min_cos2;     // 0.05^2, rounded on the host as the CPU rounds it
uniform float u_depth_scale;  // 2^-e with every q_z of this view below 2^e
uniform int u_pass;           // 0: the nearest depth; 1: the lowest index near it
uniform float u_depth_near;   // 1 + the tie tolerance
uniform sampler2D u_nearest;  // pass 0's depth buffer, read in pass 1

layout(location = 0) out int o_index;
layout(location = 1) out float o_depth;

void main() {
  // Step 3: the pixel-centre ray l = (lx, ly, 1); gl_FragCoord.xy is (col + 0.5, row + 0.5).
  precise float lx = (gl_FragCoord.x - u_c.x) * u_inv_f.x;
  precise float ly = (gl_FragCoord.y - u_c.y) * u_inv_f.y;
  vec3 n = v_n_C;
  vec3 p = v_p_C;
  precise float ln_row = ly * n.y + n.z;
  precise float ln = lx * n.x + ln_row;
  // Grazing rays, |cos(l, n)| < 0.05, miss: squared, (l.n)^2 < 0.05^2 |l|^2 |n|^2.
  precise float graze = u_min_cos2 * ((lx * lx + (ly * ly + 1.0)) * v_n2);
  if (!(ln * ln >= graze)) discard;
  precise float t = v_pn / ln;
  if (!(t > 0.0)) discard;
  precise float dx = t * lx - p.x;
  precise float dy = t * ly - p.y;
  precise float dz = t - p.z;
  precise float d2 = dx * dx + dy * dy + dz * dz;
  if (!(d2 <= v_r2)) discard;

  // Step 4. q_z = t, scaled exactly by a power of two into [0, 1).
  precise float d = t * u_depth_scale;
  o_index = v_index;
  o_depth = t;
  if (u_pass == 0) {
    gl_FragDepth = min(d, 0.99999994);  // GL_LESS keeps the nearest q_z
    return;
  }
  // Pass 1: only surfels within the tolerance of the nearest take part, and a constant depth
  // with GL_LESS lets the first of them drawn, the lowest index, keep the pixel.
  precise float near_bound = texelFetch(u_nearest, ivec2(gl_FragCoord.xy), 0).r * u_depth_near;
  if (!(d <= near_bound)) discard;
  gl_FragDepth = 0.0;
}
)glsl";

GLuint compile_shader(const GlApi& gl, GLenum type, const char* source) {
  const GLuint shader = gl.CreateShader(type);
  if (!shader) throw Unavailable("egl: glCreateShader failed");
  gl.ShaderSource(shader, 1, &source, nullptr);
  gl.CompileShader(shader);
  GLint ok = GL_FALSE;
  gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    gl.GetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::string log(std::max(length, 1), '\0');
    gl.GetShaderInfoLog(shader, GLsizei(log.size()), nullptr, log.data());
    gl.DeleteShader(shader);
    throw Unavailable(std::string("egl: the ") +
                      (type == GL_VERTEX_SHADER ? "vertex" : "fragment") +
                      " shader does not compile: " + log.c_str());
  }
  return shader;
}

GLuint link_program(const GlApi& gl) {
  const GLuint vs = compile_shader(gl, GL_VERTEX_SHADER, kVertexShader);
  GLuint fs = 0;
  try {
    fs = compile_shader(gl, GL_FRAGMENT_SHADER, kFragmentShader);
  } catch (...) {
    gl.DeleteShader(vs);
    throw;
  }
  const GLuint program = gl.CreateProgram();
  gl.AttachShader(program, vs);
  gl.AttachShader(program, fs);
  gl.LinkProgram(program);
  gl.DeleteShader(vs);  // flagged; freed with the program
  gl.DeleteShader(fs);
  GLint ok = GL_FALSE;
  gl.GetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    gl.GetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
    std::string log(std::max(length, 1), '\0');
    gl.GetProgramInfoLog(program, GLsizei(log.size()), nullptr, log.data());
    gl.DeleteProgram(program);
    throw Unavailable(std::string("egl: the shader program does not link: ") + log.c_str());
  }
  return program;
}

// A float uniform value the shaders can compare against: +-inf become +-FLT_MAX (shader
// compilers may assume finite values) and NaN, which clips nothing on the CPU, becomes the
// bound that clips nothing.
float finite_clip(float value, float if_nan) {
  if (std::isnan(value)) return if_nan;
  return std::clamp(value, -std::numeric_limits<float>::max(), std::numeric_limits<float>::max());
}

// ---------------------------------------------------------------------------------------------
// The projector

class EglProjector final : public Projector {
 public:
  EglProjector() : context_(EglContext::open(EglContext::Api::core_4_5, "egl")) {
    const EglContext::Current current = context_->make_current();
    gl_.load(*context_);
    const GlApi& gl = gl_;
    program_ = link_program(gl);
    for (int u = 0; u < int(Uniform::count); ++u)
      uniform_[u] = gl.GetUniformLocation(program_, kUniformNames[u]);
    gl.UseProgram(program_);
    gl.Uniform1i(loc(Uniform::nearest), 0);  // texture unit 0
    gl.UseProgram(0);
    gl.GenVertexArrays(1, &vertex_array_);
    gl.GenBuffers(3, buffers_);
    gl.GenFramebuffers(2, framebuffers_);
    gl.GetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &max_layers_);
    GLint texture_size = 0, fb_width = 0, fb_height = 0, viewport[2] = {0, 0};
    gl.GetIntegerv(GL_MAX_TEXTURE_SIZE, &texture_size);
    gl.GetIntegerv(GL_MAX_FRAMEBUFFER_WIDTH, &fb_width);
    gl.GetIntegerv(GL_MAX_FRAMEBUFFER_HEIGHT, &fb_height);
    gl.GetIntegerv(GL_MAX_VIEWPORT_DIMS, viewport);
    max_width_ = std::min({texture_size, fb_width, viewport[0]});
    max_height_ = std::min({texture_size, fb_height, viewport[1]});

    // Per-instance attributes straight from the cloud's planes (3, 3 and 1 floats a surfel).
    gl.BindVertexArray(vertex_array_);
    const GLint components[3] = {3, 3, 1};
    for (GLuint a = 0; a < 3; ++a) {
      gl.BindBuffer(GL_ARRAY_BUFFER, buffers_[a]);
      gl.VertexAttribPointer(a, components[a], GL_FLOAT, GL_FALSE, 0, nullptr);
      gl.EnableVertexAttribArray(a);
      gl.VertexAttribDivisor(a, 1);
    }
    gl.BindBuffer(GL_ARRAY_BUFFER, 0);
    gl.BindVertexArray(0);
    gl.check("creating the shader program, vertex array and framebuffers");
  }

  ~EglProjector() override {
    try {
      std::lock_guard lock(mutex_);
      const EglContext::Current current = context_->make_current();
      const GlApi& gl = gl_;
      release_targets();
      gl.DeleteFramebuffers(2, framebuffers_);
      gl.DeleteBuffers(3, buffers_);
      gl.DeleteVertexArrays(1, &vertex_array_);
      gl.DeleteProgram(program_);
    } catch (...) {
      // Destroying the context below frees the GL objects anyway.
    }
  }

  std::string_view name() const override { return "egl"; }

  ImageBatch project(const SurfelCloud& cloud, std::span<const Camera> cameras,
                     const ProjectOptions& options) const override {
    validate(cloud);
    const auto [w, h] = common_image_size(cameras);
    const int V = static_cast<int>(cameras.size());
    ImageBatch out(V, w, h, cloud.has_labels());
    if (V == 0 || cloud.empty()) return out;
    if (cloud.size() > std::size_t(std::numeric_limits<GLint>::max()))
      throw InvalidInput("egl: the cloud has " + std::to_string(cloud.size()) +
                         " surfels, expected at most 2^31 - 1");

    // Per view: every hit lies within r of a centre, so q_z <= (centre of the bounding sphere
    // in the camera frame).z + its radius; below 2^e with e from frexp of that bound.
    const Aabb box = bounds(cloud);
    const float max_radius = *std::max_element(cloud.radii.begin(), cloud.radii.end());
    const float sphere_radius = box.half_diagonal() + max_radius * std::fabs(options.radius_scale);
    std::vector<int> depth_exponent(V);
    for (int v = 0; v < V; ++v) {
      float far = (cameras[v].X_CW() * box.centre()).z() + sphere_radius;
      if (!(far > 1e-30f)) far = 1e-30f;  // all behind the camera (or NaN): nothing is drawn
      far = std::min(far, std::numeric_limits<float>::max());
      int e = 0;
      std::frexp(far, &e);
      depth_exponent[v] = e + 1;  // a factor of 2 to spare for rounding
    }

    {
      std::lock_guard lock(mutex_);
      const EglContext::Current current = context_->make_current();
      render(cloud, cameras, options, depth_exponent, out);
    }

    // Host side: mask and label from the index plane; +inf depth where empty.
    const std::size_t ppv = out.pixels_per_view();
    tbb::parallel_for(0, V, [&](int v) {
      const std::size_t base = std::size_t(v) * ppv;
      for (std::size_t i = base; i < base + ppv; ++i) {
        const std::int32_t j = out.index[i];
        if (j < 0) {
          out.index[i] = ImageBatch::kEmptyIndex;
          out.depth[i] = std::numeric_limits<float>::infinity();
          continue;
        }
        out.mask[i] = 1;
        if (!out.label.empty()) out.label[i] = static_cast<std::int16_t>(cloud.labels[j]);
      }
    });
    return out;
  }

 private:
  enum class Uniform {
    R_CW,
    t_CW,
    f,
    c,
    size,
    radius_scale,
    clip,
    back_face_culling,
    inv_f,
    min_cos2,
    depth_scale,
    pass,
    depth_near,
    nearest,
    count
  };
  static constexpr const char* kUniformNames[] = {
      "u_R_CW",       "u_t_CW",         "u_f",           "u_c",
      "u_size",       "u_radius_scale", "u_clip",        "u_back_face_culling",
      "u_inv_f",      "u_min_cos2",     "u_depth_scale", "u_pass",
      "u_depth_near", "u_nearest"};
  GLint loc(Uniform u) const { return uniform_[int(u)]; }

  // The outputs, index (R32I) and q_z (R32F) array textures of w x h x layers, and one view's
  // scratch depth buffers (nearest depth, first-candidate test), reused across calls.
  void ensure_targets(int w, int h, int layers) const {
    if (target_width_ == w && target_height_ == h && target_layers_ >= layers) return;
    release_targets();
    const GlApi& gl = gl_;
    gl.GenTextures(4, targets_);
    const GLenum formats[4] = {GL_R32I, GL_R32F, GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT32F};
    for (int k = 0; k < 4; ++k) {
      const GLenum target = k < 2 ? GL_TEXTURE_2D_ARRAY : GL_TEXTURE_2D;
      gl.BindTexture(target, targets_[k]);
      if (k < 2) {
        gl.TexStorage3D(target, 1, formats[k], w, h, layers);
      } else {
        gl.TexStorage2D(target, 1, formats[k], w, h);
      }
      gl.TexParameteri(target, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
      gl.TexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
      gl.BindTexture(target, 0);
    }
    target_width_ = w;
    target_height_ = h;
    target_layers_ = layers;

    // Pass 0 renders depth only; pass 1 the two outputs (layers attached per view).
    gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffers_[0]);
    gl.FramebufferTexture(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, targets_[kNearest], 0);
    const GLenum none = GL_NONE;
    gl.DrawBuffers(1, &none);
    check_framebuffer("depth-only");
    gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffers_[1]);
    gl.FramebufferTexture(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, targets_[kFirst], 0);
    gl.FramebufferTextureLayer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, targets_[kIndex], 0, 0);
    gl.FramebufferTextureLayer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, targets_[kDepth], 0, 0);
    const GLenum outputs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    gl.DrawBuffers(2, outputs);
    check_framebuffer("R32I + R32F + DEPTH_COMPONENT32F");
    gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
    gl.check("allocating the render targets");
  }

  void check_framebuffer(const char* what) const {
    const GLenum status = gl_.CheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE)
      throw Unavailable(std::string("egl: the ") + what +
                        " framebuffer is incomplete: " + hex(status));
  }

  void release_targets() const {
    if (target_layers_ == 0) return;
    gl_.DeleteTextures(4, targets_);
    std::fill(std::begin(targets_), std::end(targets_), 0u);
    target_width_ = target_height_ = target_layers_ = 0;
  }

  // Draws every view into its layers and reads index and depth back into `out`. Runs with the
  // context current and the mutex held.
  void render(const SurfelCloud& cloud, std::span<const Camera> cameras,
              const ProjectOptions& options, const std::vector<int>& depth_exponent,
              ImageBatch& out) const {
    const GlApi& gl = gl_;
    const int w = out.width, h = out.height, V = out.views;
    if (w > max_width_ || h > max_height_)
      throw Unavailable("egl: image size " + std::to_string(w) + "x" + std::to_string(h) +
                        " exceeds this renderer's limit of " + std::to_string(max_width_) + "x" +
                        std::to_string(max_height_));
    const std::size_t ppv = out.pixels_per_view();
    const int chunk = int(std::clamp<std::size_t>(
        kMaxTargetBytes / (ppv * 8), 1, std::min<std::size_t>(V, std::max(max_layers_, 1))));

    // The cloud, once per call.
    const std::size_t n = cloud.size();
    const void* planes[3] = {cloud.positions.data(), cloud.normals.data(), cloud.radii.data()};
    const std::size_t bytes[3] = {n * 12, n * 12, n * 4};
    for (int a = 0; a < 3; ++a) {
      gl.BindBuffer(GL_ARRAY_BUFFER, buffers_[a]);
      gl.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(bytes[a]), planes[a], GL_STREAM_DRAW);
    }
    gl.BindBuffer(GL_ARRAY_BUFFER, 0);
    gl.check("uploading the cloud");

    gl.UseProgram(program_);
    gl.Uniform2i(loc(Uniform::size), w, h);
    gl.Uniform1f(loc(Uniform::radius_scale), options.radius_scale);
    gl.Uniform2f(loc(Uniform::clip),
                 finite_clip(options.near_clip, -std::numeric_limits<float>::max()),
                 finite_clip(options.far_clip, std::numeric_limits<float>::max()));
    gl.Uniform1i(loc(Uniform::back_face_culling), options.back_face_culling ? 1 : 0);
    const float min_ray_cos = kMinRayCos;
    gl.Uniform1f(loc(Uniform::min_cos2), min_ray_cos * min_ray_cos);
    gl.Uniform1f(loc(Uniform::depth_near), kDepthNear);

    gl.BindVertexArray(vertex_array_);
    gl.Viewport(0, 0, w, h);
    gl.Disable(GL_BLEND);
    gl.Disable(GL_CULL_FACE);
    gl.Disable(GL_SCISSOR_TEST);
    gl.Enable(GL_DEPTH_TEST);
    gl.DepthFunc(GL_LESS);
    gl.DepthMask(GL_TRUE);
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    gl.ActiveTexture(GL_TEXTURE0);

    const GLint empty_index[4] = {ImageBatch::kEmptyIndex, 0, 0, 0};
    const GLfloat zero[4] = {0.f, 0.f, 0.f, 0.f};  // empty pixels' depth is set on the host
    const GLfloat far_depth = 1.f;
    const GLsizei instances = GLsizei(cloud.size());
    for (int first = 0; first < V; first += chunk) {
      const int layers = std::min(chunk, V - first);
      ensure_targets(w, h, layers);
      for (int layer = 0; layer < layers; ++layer) {
        // Cameras share an image size, not necessarily focal lengths and principal point.
        const Camera& cam = cameras[first + layer];
        gl.Uniform2f(loc(Uniform::f), cam.K.fx, cam.K.fy);
        gl.Uniform2f(loc(Uniform::c), cam.K.cx, cam.K.cy);
        gl.Uniform2f(loc(Uniform::inv_f), 1.f / cam.K.fx, 1.f / cam.K.fy);
        const Eigen::Isometry3f X_CW = cam.X_CW();
        const Eigen::Matrix3f R_CW = X_CW.linear();  // column-major, as GL expects
        const Eigen::Vector3f t_CW = X_CW.translation();
        gl.UniformMatrix3fv(loc(Uniform::R_CW), 1, GL_FALSE, R_CW.data());
        gl.Uniform3f(loc(Uniform::t_CW), t_CW.x(), t_CW.y(), t_CW.z());
        gl.Uniform1f(loc(Uniform::depth_scale), std::ldexp(1.f, -depth_exponent[first + layer]));

        // Pass 0: the nearest q_z of each pixel (step 4's z-buffer).
        gl.BindTexture(GL_TEXTURE_2D, 0);  // not sampled while it is the depth attachment
        gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffers_[0]);
        gl.ClearBufferfv(GL_DEPTH, 0, &far_depth);
        gl.Uniform1i(loc(Uniform::pass), 0);
        gl.DrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, instances);

        // Pass 1: among the surfels within the tolerance of that depth, the lowest index.
        // Instances go in index order and GL keeps primitive order, so the first candidate
        // drawn is the lowest index.
        gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffers_[1]);
        gl.FramebufferTextureLayer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, targets_[kIndex], 0,
                                   layer);
        gl.FramebufferTextureLayer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, targets_[kDepth], 0,
                                   layer);
        gl.ClearBufferiv(GL_COLOR, 0, empty_index);
        gl.ClearBufferfv(GL_COLOR, 1, zero);
        gl.ClearBufferfv(GL_DEPTH, 0, &far_depth);
        gl.BindTexture(GL_TEXTURE_2D, targets_[kNearest]);
        gl.Uniform1i(loc(Uniform::pass), 1);
        gl.DrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, instances);
      }
      gl.check("drawing the views");

      // One read-back per plane for the whole chunk, straight into the batch.
      const std::size_t offset = std::size_t(first) * ppv, count = std::size_t(layers) * ppv;
      gl.GetTextureSubImage(targets_[kIndex], 0, 0, 0, 0, w, h, layers, GL_RED_INTEGER, GL_INT,
                            GLsizei(count * 4), out.index.data() + offset);
      gl.GetTextureSubImage(targets_[kDepth], 0, 0, 0, 0, w, h, layers, GL_RED, GL_FLOAT,
                            GLsizei(count * 4), out.depth.data() + offset);
      gl.check("reading the views back");
    }
    gl.BindTexture(GL_TEXTURE_2D, 0);
    gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
    gl.BindVertexArray(0);
    gl.UseProgram(0);
  }

  static constexpr int kIndex = 0, kDepth = 1, kNearest = 2, kFirst = 3;  // targets_

  std::unique_ptr<EglContext> context_;
  GlApi gl_;
  // A GL context is current on one thread at a time: project() calls take turns.
  mutable std::mutex mutex_;
  GLuint program_ = 0, vertex_array_ = 0;
  GLuint framebuffers_[2] = {0, 0};  // pass 0 (depth only), pass 1 (outputs)
  GLuint buffers_[3] = {0, 0, 0};    // positions, normals, radii
  GLint uniform_[int(Uniform::count)] = {};
  GLint max_layers_ = 0, max_width_ = 0, max_height_ = 0;
  mutable GLuint targets_[4] = {0, 0, 0, 0};  // index, depth (arrays); nearest, first (2D)
  mutable int target_width_ = 0, target_height_ = 0, target_layers_ = 0;
};

}  // namespace

std::unique_ptr<Projector> make_egl_projector() {
  return std::make_unique<EglProjector>();
}

}  // namespace detail

EglRendererInfo egl_renderer_info() {
  return EglContext::open(EglContext::Api::core_4_5, "egl")->info();
}

}  // namespace partgrasp
