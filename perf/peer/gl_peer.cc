// gl_peer: the llvmpipe side of the rasterizer comparison (../shared/design/performance.md
// section 2). Renders one of Gloam's parametric scenes (the very same triangles, made by
// scene/builtin.cc) with OpenGL 4.5 core into render targets that hold what Gloam's G-buffer
// holds, times clear + draw + glFinish per frame, and prints one JSON line of the shape
// gloam_bench_frame prints, so perf/peer/compare.py can put the two side by side.
//
// Headless through EGL surfaceless (no window system, no GPU): Mesa picks llvmpipe. GL entry
// points come straight from glvnd's libOpenGL (GL_GLEXT_PROTOTYPES), so no loader library is
// needed. The llvmpipe thread count is LP_NUM_THREADS, read by Mesa when the context is made.
//
// Render targets (the closest GL formats to core/gbuffer.h, all 32-bit like Gloam's planes):
//   RT0 RGBA32F   normal.xyz (unit, world = clip space here), roughness
//   RT1 RGBA32F   albedo.rgb (linear), metalness
//   RT2 RGBA32UI  materialId, instanceId, primitiveId (gl_PrimitiveID), coverage (1)
//   depth DEPTH_COMPONENT32F, cleared to 1, test LESS (Gloam: depth cleared to 0, GREATER).
// 52 bytes per pixel against Gloam's 49 (9 float + 3 uint32 planes + uint8 coverage).
#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "core/error.h"
#include "core/gbuffer.h"
#include "io/io.h"
#include "scene/builtin.h"

namespace {

[[noreturn]] void Fail(const std::string& what) {
  std::fprintf(stderr, "gl_peer: %s\n", what.c_str());
  std::exit(1);
}

struct Options {
  std::string scene = "mesh:100000";
  int width = 1280, height = 720;
  int frames = 20;
  int threads = -1;     // -1: leave LP_NUM_THREADS as the environment has it
  std::string dumpExr;  // optional: the last frame as a Gloam G-buffer EXR
};

void Usage() {
  std::fprintf(stderr,
               "usage: gl_peer [--scene mesh:N|soup:N:A|quads:K|quadsb:K] [--size WxH] [--frames F]\n"
               "               [--threads N (sets LP_NUM_THREADS)] [--dump-exr FILE]\n");
  std::exit(2);
}

int ParseInt(const std::string& opt, const std::string& s, int lo, int hi) {
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || v < lo || v > hi)
    Fail(opt + ": expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + s + "'");
  return int(v);
}

Options ParseArgs(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) Usage();
      return argv[++i];
    };
    if (a == "--scene") {
      o.scene = value();
    } else if (a == "--size") {
      const std::string s = value();
      const size_t x = s.find('x');
      if (x == std::string::npos) Fail("--size: expected WxH, got '" + s + "'");
      o.width = ParseInt("--size", s.substr(0, x), 1, 16384);
      o.height = ParseInt("--size", s.substr(x + 1), 1, 16384);
    } else if (a == "--frames") {
      o.frames = ParseInt("--frames", value(), 1, 100000);
    } else if (a == "--threads") {
      o.threads = ParseInt("--threads", value(), 0, 1024);
    } else if (a == "--dump-exr") {
      o.dumpExr = value();
    } else {
      Usage();
    }
  }
  // Identity MVP only makes sense for the parametric scenes, whose vertices are in clip space.
  const std::string& s = o.scene;
  if (!(s.rfind("mesh:", 0) == 0 || s.rfind("soup:", 0) == 0 || s.rfind("quads:", 0) == 0 ||
        s.rfind("quadsb:", 0) == 0))
    Fail("--scene: only the parametric scenes mesh:N, soup:N:A, quads:K, quadsb:K are supported");
  return o;
}

// ---- EGL / GL setup ----

void InitContext() {
  auto getPlatformDisplay =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (!getPlatformDisplay) Fail("EGL has no eglGetPlatformDisplayEXT (install libegl-mesa0)");
  EGLDisplay dpy = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (dpy == EGL_NO_DISPLAY) Fail("no EGL surfaceless display (install libegl-mesa0 libgl1-mesa-dri)");
  EGLint major = 0, minor = 0;
  if (!eglInitialize(dpy, &major, &minor)) Fail("eglInitialize failed");
  const char* ext = eglQueryString(dpy, EGL_EXTENSIONS);
  if (!ext || !std::strstr(ext, "EGL_KHR_no_config_context") || !std::strstr(ext, "EGL_KHR_surfaceless_context"))
    Fail("EGL lacks EGL_KHR_no_config_context / EGL_KHR_surfaceless_context");
  if (!eglBindAPI(EGL_OPENGL_API)) Fail("eglBindAPI(EGL_OPENGL_API) failed");
  const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                            EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  EGLContext ctx = eglCreateContext(dpy, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attribs);
  if (ctx == EGL_NO_CONTEXT) Fail("cannot create an OpenGL 4.5 core context");
  if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) Fail("eglMakeCurrent failed");
}

void CheckGl(const char* where) {
  const GLenum e = glGetError();
  if (e != GL_NO_ERROR) Fail(std::string("GL error ") + std::to_string(e) + " at " + where);
}

GLuint CompileShader(GLenum type, const char* src) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[4096] = {};
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    Fail(std::string("shader compile failed: ") + log);
  }
  return s;
}

// The vertex work a real renderer does: one matrix per instance (identity here, as
// performance.md prescribes; still multiplied so the cost is there).
const char* kVertexShader = R"(#version 450 core
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec2 aUv;
uniform mat4 uClipFromObject;
uniform mat3 uNormalMatrix;
out vec3 vNormal;
out vec2 vUv;
void main() {
  gl_Position = uClipFromObject * vec4(aPosition, 1.0);
  vNormal = uNormalMatrix * aNormal;
  vUv = aUv;
}
)";

// Gloam's G-buffer rules (core/gbuffer.h): unit normal, flipped on back faces of double-sided
// materials; albedo = base colour factor (these scenes have no texture or vertex colour).
const char* kFragmentShader = R"(#version 450 core
in vec3 vNormal;
in vec2 vUv;
uniform vec3 uAlbedo;
uniform float uRoughness;
uniform float uMetalness;
uniform uint uMaterialId;
uniform uint uInstanceId;
layout(location = 0) out vec4 oNormalRoughness;
layout(location = 1) out vec4 oAlbedoMetalness;
layout(location = 2) out uvec4 oIds;
void main() {
  vec3 n = normalize(vNormal);
  if (!gl_FrontFacing) n = -n;
  oNormalRoughness = vec4(n, uRoughness);
  oAlbedoMetalness = vec4(uAlbedo, uMetalness);
  oIds = uvec4(uMaterialId, uInstanceId, uint(gl_PrimitiveID), 1u);
}
)";

struct GpuMesh {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLsizei indexCount = 0;
};

// Interleaved position(3f), normal(3f), uv(2f): performance.md's vertex format.
GpuMesh Upload(const gloam::Mesh& m) {
  std::vector<float> v(size_t(m.vertexCount()) * 8);
  for (uint32_t i = 0; i < m.vertexCount(); ++i) {
    float* p = &v[size_t(i) * 8];
    p[0] = m.px[i], p[1] = m.py[i], p[2] = m.pz[i];
    p[3] = m.nx[i], p[4] = m.ny[i], p[5] = m.nz[i];
    p[6] = m.u.empty() ? 0.0f : m.u[i];
    p[7] = m.v.empty() ? 0.0f : m.v[i];
  }
  GpuMesh g;
  glCreateBuffers(1, &g.vbo);
  glNamedBufferStorage(g.vbo, GLsizeiptr(v.size() * sizeof(float)), v.data(), 0);
  glCreateBuffers(1, &g.ibo);
  glNamedBufferStorage(g.ibo, GLsizeiptr(m.indices.size() * sizeof(uint32_t)), m.indices.data(), 0);
  glCreateVertexArrays(1, &g.vao);
  glVertexArrayVertexBuffer(g.vao, 0, g.vbo, 0, 8 * sizeof(float));
  glVertexArrayElementBuffer(g.vao, g.ibo);
  const GLuint sizes[3] = {3, 3, 2}, offsets[3] = {0, 3, 6};
  for (GLuint a = 0; a < 3; ++a) {
    glEnableVertexArrayAttrib(g.vao, a);
    glVertexArrayAttribFormat(g.vao, a, GLint(sizes[a]), GL_FLOAT, GL_FALSE, offsets[a] * sizeof(float));
    glVertexArrayAttribBinding(g.vao, a, 0);
  }
  g.indexCount = GLsizei(m.indices.size());
  return g;
}

GLuint MakeTexture(GLenum format, int w, int h) {
  GLuint t = 0;
  glCreateTextures(GL_TEXTURE_2D, 1, &t);
  glTextureStorage2D(t, 1, format, w, h);
  return t;
}

std::string JsonString(const std::string& s) {
  std::string r = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') r += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;  // control characters: dropped
    r += c;
  }
  return r + "\"";
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = ParseArgs(argc, argv);
  // Before the driver loads: Mesa reads these when the display / context is created. The
  // environment wins for the driver choice, so a caller can point this at another driver.
  if (opt.threads >= 0) setenv("LP_NUM_THREADS", std::to_string(opt.threads).c_str(), 1);
  setenv("GALLIUM_DRIVER", "llvmpipe", 0);
  setenv("LIBGL_ALWAYS_SOFTWARE", "1", 0);

  gloam::Scene scene;
  try {
    scene = gloam::MakeOrLoadScene(opt.scene, opt.width, opt.height);
  } catch (const gloam::InputError& e) {
    Fail(e.what());
  }

  InitContext();
  const std::string renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  if (renderer.find("llvmpipe") == std::string::npos)
    std::fprintf(stderr, "gl_peer: warning: GL_RENDERER is '%s', not llvmpipe\n", renderer.c_str());

  GLuint program = glCreateProgram();
  glAttachShader(program, CompileShader(GL_VERTEX_SHADER, kVertexShader));
  glAttachShader(program, CompileShader(GL_FRAGMENT_SHADER, kFragmentShader));
  glLinkProgram(program);
  GLint linked = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &linked);
  if (!linked) {
    char log[4096] = {};
    glGetProgramInfoLog(program, sizeof log, nullptr, log);
    Fail(std::string("program link failed: ") + log);
  }
  const GLint uClip = glGetUniformLocation(program, "uClipFromObject");
  const GLint uNormal = glGetUniformLocation(program, "uNormalMatrix");
  const GLint uAlbedo = glGetUniformLocation(program, "uAlbedo");
  const GLint uRough = glGetUniformLocation(program, "uRoughness");
  const GLint uMetal = glGetUniformLocation(program, "uMetalness");
  const GLint uMat = glGetUniformLocation(program, "uMaterialId");
  const GLint uInst = glGetUniformLocation(program, "uInstanceId");

  std::vector<GpuMesh> meshes;
  for (const gloam::Mesh& m : scene.meshes) meshes.push_back(Upload(m));

  const int W = opt.width, H = opt.height;
  const GLuint rt0 = MakeTexture(GL_RGBA32F, W, H), rt1 = MakeTexture(GL_RGBA32F, W, H);
  const GLuint rt2 = MakeTexture(GL_RGBA32UI, W, H), depthTex = MakeTexture(GL_DEPTH_COMPONENT32F, W, H);
  GLuint fbo = 0;
  glCreateFramebuffers(1, &fbo);
  glNamedFramebufferTexture(fbo, GL_COLOR_ATTACHMENT0, rt0, 0);
  glNamedFramebufferTexture(fbo, GL_COLOR_ATTACHMENT1, rt1, 0);
  glNamedFramebufferTexture(fbo, GL_COLOR_ATTACHMENT2, rt2, 0);
  glNamedFramebufferTexture(fbo, GL_DEPTH_ATTACHMENT, depthTex, 0);
  const GLenum drawBuffers[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
  glNamedFramebufferDrawBuffers(fbo, 3, drawBuffers);
  if (glCheckNamedFramebufferStatus(fbo, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) Fail("framebuffer incomplete");

  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glViewport(0, 0, W, H);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_CULL_FACE);  // the parametric materials are double-sided
  glDisable(GL_BLEND);
  glUseProgram(program);
  GLuint query = 0;
  glCreateQueries(GL_SAMPLES_PASSED, 1, &query);
  CheckGl("setup");

  const float zero[4] = {0, 0, 0, 0}, farDepth = 1.0f;
  const GLuint noIds[4] = {gloam::kNoId, gloam::kNoId, gloam::kNoId, 0};
  auto frame = [&] {
    glClearNamedFramebufferfv(fbo, GL_COLOR, 0, zero);
    glClearNamedFramebufferfv(fbo, GL_COLOR, 1, zero);
    glClearNamedFramebufferuiv(fbo, GL_COLOR, 2, noIds);
    glClearNamedFramebufferfv(fbo, GL_DEPTH, 0, &farDepth);
    glBeginQuery(GL_SAMPLES_PASSED, query);
    for (size_t i = 0; i < scene.instances.size(); ++i) {
      const gloam::Instance& inst = scene.instances[i];
      const gloam::Mesh& mesh = scene.meshes[inst.mesh];
      const gloam::Material& mat = scene.materials[mesh.material];
      // Identity camera: clip = world for these scenes; the instance transform is applied.
      const gloam::mat4 m = gloam::mat4(inst.worldFromObject);
      const gloam::mat3 nm = glm::transpose(glm::inverse(gloam::mat3(m)));
      glUniformMatrix4fv(uClip, 1, GL_FALSE, &m[0][0]);
      glUniformMatrix3fv(uNormal, 1, GL_FALSE, &nm[0][0]);
      glUniform3f(uAlbedo, mat.baseColorFactor.x, mat.baseColorFactor.y, mat.baseColorFactor.z);
      glUniform1f(uRough, mat.roughness);
      glUniform1f(uMetal, mat.metallic);
      glUniform1ui(uMat, mesh.material);
      glUniform1ui(uInst, GLuint(i));
      glBindVertexArray(meshes[inst.mesh].vao);
      glDrawElements(GL_TRIANGLES, meshes[inst.mesh].indexCount, GL_UNSIGNED_INT, nullptr);
    }
    glEndQuery(GL_SAMPLES_PASSED);
    glFinish();
  };

  // One untimed frame first: llvmpipe JIT-compiles shader and state variants on first use.
  frame();
  std::vector<double> ms;
  std::vector<GLuint64> passed;
  for (int f = 0; f < opt.frames; ++f) {
    const auto t0 = std::chrono::steady_clock::now();
    frame();
    const auto t1 = std::chrono::steady_clock::now();
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    GLuint64 n = 0;
    glGetQueryObjectui64v(query, GL_QUERY_RESULT, &n);  // ready: glFinish has run
    passed.push_back(n);
  }
  CheckGl("frames");
  for (GLuint64 n : passed)
    if (n != passed[0]) Fail("fragments passed differ between frames: " + std::to_string(n) + " vs " + std::to_string(passed[0]));

  // Checksums from the last frame.
  const size_t px = size_t(W) * H;
  std::vector<float> depth(px), nr(px * 4), am(px * 4);
  std::vector<GLuint> ids(px * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glGetTextureImage(depthTex, 0, GL_DEPTH_COMPONENT, GL_FLOAT, GLsizei(px * sizeof(float)), depth.data());
  glGetTextureImage(rt0, 0, GL_RGBA, GL_FLOAT, GLsizei(px * 4 * sizeof(float)), nr.data());
  glGetTextureImage(rt1, 0, GL_RGBA, GL_FLOAT, GLsizei(px * 4 * sizeof(float)), am.data());
  glGetTextureImage(rt2, 0, GL_RGBA_INTEGER, GL_UNSIGNED_INT, GLsizei(px * 4 * sizeof(GLuint)), ids.data());
  CheckGl("readback");
  uint64_t covered = 0, coverageMismatch = 0;
  double sumNormalZ = 0;
  for (size_t i = 0; i < px; ++i) {
    const bool written = depth[i] < 1.0f;
    coverageMismatch += written != (ids[i * 4 + 3] == 1u);
    if (!written) continue;
    ++covered;
    sumNormalZ += nr[i * 4 + 2];
  }
  if (coverageMismatch) Fail(std::to_string(coverageMismatch) + " pixels where depth and the coverage channel disagree");

  if (!opt.dumpExr.empty()) {
    // The last frame as Gloam's G-buffer: rows flipped (GL's row 0 is the bottom), depth from GL
    // window depth d = 0.5 z + 0.5 to Gloam's 0.5 - 0.5 z = 1 - d (cleared 1 becomes 0).
    gloam::GBuffer g;
    g.Allocate(W, H);
    g.Clear();
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const size_t i = size_t(H - 1 - y) * W + x;
        if (ids[i * 4 + 3] != 1u) continue;
        g.depth.at(x, y) = 1.0f - depth[i];
        g.normalX.at(x, y) = nr[i * 4 + 0];
        g.normalY.at(x, y) = nr[i * 4 + 1];
        g.normalZ.at(x, y) = nr[i * 4 + 2];
        g.roughness.at(x, y) = nr[i * 4 + 3];
        g.albedoR.at(x, y) = am[i * 4 + 0];
        g.albedoG.at(x, y) = am[i * 4 + 1];
        g.albedoB.at(x, y) = am[i * 4 + 2];
        g.metalness.at(x, y) = am[i * 4 + 3];
        g.materialId.at(x, y) = ids[i * 4 + 0];
        g.instanceId.at(x, y) = ids[i * 4 + 1];
        g.primitiveId.at(x, y) = ids[i * 4 + 2];
        g.coverage.at(x, y) = 1;
      }
    try {
      gloam::WriteGBufferExr(opt.dumpExr, g);
    } catch (const gloam::InputError& e) {
      Fail(e.what());
    }
  }

  std::vector<double> sorted = ms;
  std::sort(sorted.begin(), sorted.end());
  const size_t n = sorted.size();
  const double median = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
  // Threads as llvmpipe sees them: LP_NUM_THREADS, else its default of one per CPU.
  int threads = int(std::thread::hardware_concurrency());
  if (const char* t = std::getenv("LP_NUM_THREADS")) threads = std::atoi(t);
  std::printf(
      "{\"renderer\":\"llvmpipe\",\"scene\":%s,\"width\":%d,\"height\":%d,\"threads\":%d,\"frames\":%d,"
      "\"best_ms\":%.3f,\"median_ms\":%.3f,\"covered\":%.6f,\"passed_fragments\":%llu,\"sum_normal_z\":%.3f,"
      "\"gl_renderer\":%s}\n",
      JsonString(opt.scene).c_str(), W, H, threads, opt.frames, sorted.front(), median, double(covered) / double(px),
      static_cast<unsigned long long>(passed[0]), sumNormalZ, JsonString(renderer).c_str());
  return 0;
}
