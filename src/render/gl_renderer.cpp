#include "render/gl_renderer.h"

#include <epoxy/gl.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "render/gl_program.h"
#include "render/gl_shadow.h"
#include "render/shaders.h"
#include "render/strand_raster.h"
#include "render/strand_shading.h"
#include "render/strand_texture.h"

namespace hairlod::render {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// m: how far behind its surface the head casts its shadow into the opacity layers
constexpr float kHeadCasterOffset = 0.01f;

// one Curve / Piece of common.glsl (std430)
struct CurveRecord {
  float brightness, alpha;
  std::uint32_t flags, first, count;
};
struct PieceRecord {
  float alpha;
  std::uint32_t flags;
  float shadow_opacity, texture_scale;
};

void put(float* dst, const Eigen::Matrix4f& m) {
  std::memcpy(dst, m.data(), sizeof(float) * 16);  // column-major, as GLSL reads it
}
void put(float* dst, const Vec3& v, float w = 0.0f) {
  dst[0] = v.x();
  dst[1] = v.y();
  dst[2] = v.z();
  dst[3] = w;
}

// a GL buffer that grows (to 1.5× what is asked) and is refilled with glNamedBufferSubData
struct Buffer {
  GLuint id = 0;
  std::size_t capacity = 0;
  void upload(const void* data, std::size_t bytes) {
    if (!id) glCreateBuffers(1, &id);
    if (bytes > capacity) {
      capacity = std::max<std::size_t>(bytes + bytes / 2, 256);
      glNamedBufferData(id, static_cast<GLsizeiptr>(capacity), nullptr, GL_DYNAMIC_DRAW);
    }
    if (bytes) glNamedBufferSubData(id, 0, static_cast<GLsizeiptr>(bytes), data);
  }
  template <class T>
  void upload(const std::vector<T>& v) {
    upload(v.data(), v.size() * sizeof(T));
  }
  void destroy() {
    if (id) glDeleteBuffers(1, &id);
    id = 0;
    capacity = 0;
  }
};

constexpr GLuint kRestart = 0xFFFFFFFFu;

// ranges of an index buffer drawn with one glMultiDrawElements
struct DrawRuns {
  std::vector<GLsizei> count;
  std::vector<const void*> offset;
  void clear() {
    count.clear();
    offset.clear();
  }
  // indices [first, first + n), merged with the previous range when they touch
  void add(int first, int n) {
    if (n <= 0) return;
    const std::uintptr_t at = static_cast<std::uintptr_t>(first) * sizeof(GLuint);
    if (!count.empty() &&
        reinterpret_cast<std::uintptr_t>(offset.back()) + count.back() * sizeof(GLuint) == at) {
      count.back() += n;
      return;
    }
    count.push_back(n);
    offset.push_back(reinterpret_cast<const void*>(at));
  }
  bool empty() const { return count.empty(); }
  void draw(GLenum mode) const {
    if (!count.empty())
      glMultiDrawElements(mode, count.data(), GL_UNSIGNED_INT, offset.data(),
                          static_cast<GLsizei>(count.size()));
  }
};

}  // namespace

struct GlRenderer::Impl {
  RenderDesc desc;
  int width = 0, height = 0, samples = 1;
  RenderTimings timings;
  // programs
  GLuint background = 0, accumulate = 0, head = 0, surface = 0, shadow_head = 0, shadow_surface = 0;
  // strands: [opaque, coverage-masked] (lines, or ribbons wider than a pixel; not built for
  // the CPU strand path)
  GLuint strand_lines[2] = {0, 0}, strand_ribbons[2] = {0, 0};
  // the CPU strand path (RenderDesc::StrandRaster): the points shaded (point_colors, with
  // the opacity maps read back after the shadow pass) and put in window coordinates
  // (raster_points) on the CPU; StrandRasterizer draws them into the resolved image read
  // back with its depth (frame_rgba, frame_depth: GL rows, bottom-up)
  bool cpu_strands = false;
  bool cpu_image = false;  // this sub-frame's image is frame_rgba (it had strands to draw)
  GLuint resolve_depth = 0;
  std::vector<ShadingCurve> shading_curves;
  std::vector<std::uint32_t> point_colors;
  StrandRasterizer rasterizer;
  std::vector<RasterCurve> raster_curves;
  std::vector<RasterPoint> raster_points;
  std::vector<float> frame_depth;
  std::vector<std::uint8_t> frame_rgba;  // every read-back lands here first (readColor)
  // framebuffers: multisampled target, resolved image, motion-blur accumulation
  GLuint msaa_fbo = 0, msaa_color = 0, msaa_depth = 0;
  GLuint resolve_fbo = 0, resolve_tex = 0;
  GLuint accum_fbo = 0, accum_tex = 0;
  OpacityShadowMap shadow;
  GLuint strand_tex = 0;
  float strand_tex_mean_alpha = 0.5f;
  int strand_tex_strands = 32;
  GLuint ubo = 0;
  // vertex arrays and buffers
  GLuint strand_vao = 0, surface_vao = 0, head_vao = 0, empty_vao = 0;
  Buffer strand_xyz[6], strand_curve, strand_index;
  Buffer surface_xyz[6], surface_piece, surface_uv, surface_index;
  Buffer curve_ssbo, piece_ssbo;
  Buffer head_vertices, head_index;
  const TriangleMesh* head_mesh = nullptr;
  int head_index_count = 0;
  // layout caches: what the index and id buffers were built from
  std::vector<int> curve_first_built;
  std::vector<std::pair<const void*, int>> pieces_built;
  int strand_index_count = 0, surface_index_count = 0;
  std::vector<int> curve_index_first;  // per curve: its first main-pass index (curves + 1)
  // the shadow pass's strand segments (point pairs, on the CPU: OpacityShadowMap::addStrands),
  // per curve its first pair (curves + 1), and per pair the frame's opacity
  std::vector<std::uint32_t> shadow_pairs;
  std::vector<int> curve_shadow_first;
  std::vector<float> shadow_opacity;
  std::vector<int> piece_index_first;  // per surface piece: its first index (pieces + 1)
  // per frame: the main pass's strand runs ([0] opaque, [1] coverage-masked) and surface
  // runs ([0] strips, two-sided; [1] cluster tubes, back faces culled)
  DrawRuns strand_runs[2], surface_runs[2];
  bool use_lines_list = true;  // GL_LINES pairs (faster on llvmpipe than restarted strips)
  int shadow_segments = 16;    // the shadow pass keeps at least this many segments of a curve
  // scratch (kept between frames)
  std::vector<std::uint32_t> scratch_u32, scratch_u32b;
  std::vector<float> scratch_f;
  std::vector<CurveRecord> curves;
  std::vector<PieceRecord> pieces;
  FrameBlock frame{};
  bool accumulating = false;
  bool synchronous = false;  // glFinish after each part (timings by part)

  void init(int w, int h, const RenderDesc& d);
  void destroy();
  void uploadLayout(const DrawList& list);
  void uploadFrame(const DrawList& list, const Eigen::Matrix4f& light);
  void uploadHead(const TriangleMesh* mesh);
  void drawSubframe(const DrawList& list);
  void drawShadowPass(const DrawList& list);
  void drawMainPass(const DrawList& list);
  void resolve();
  void drawCpuStrands(const DrawList& list);
  void sync() const {
    if (synchronous) glFinish();
  }
  void readColor(GLuint fbo);  // fbo's colour into frame_rgba (GL rows, RGBA8)
  void readBack(GLuint fbo, Image& out);
};

void GlRenderer::Impl::init(int w, int h, const RenderDesc& d) {
  desc = d;
  width = w;
  height = h;
  GLint max_size = 0, max_samples = 1;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  if (w < 1 || h < 1 || w > max_size || h > max_size)
    throw RenderError("image size " + std::to_string(w) + "x" + std::to_string(h) +
                      ": expected 1.." + std::to_string(max_size) + " pixels each way");
  samples = std::clamp(d.msaa, 1, std::max(max_samples, 1));
  if (const char* e = std::getenv("HAIRLOD_STRAND_PRIMITIVE"))
    use_lines_list = std::string(e) != "strips";

  // programs
  using S = ShaderStage;
  namespace k = shaders;
  background = linkProgram("background", {S{GL_VERTEX_SHADER, k::k_fullscreen_vert, ""},
                                          S{GL_FRAGMENT_SHADER, k::k_background_frag, ""}});
  accumulate = linkProgram("accumulate", {S{GL_VERTEX_SHADER, k::k_fullscreen_vert, ""},
                                          S{GL_FRAGMENT_SHADER, k::k_accumulate_frag, ""}});
  head = linkProgram(
      "head", {S{GL_VERTEX_SHADER, k::k_head_vert, ""}, S{GL_FRAGMENT_SHADER, k::k_head_frag, ""}});
  surface = linkProgram("surface", {S{GL_VERTEX_SHADER, k::k_surface_vert, ""},
                                    S{GL_FRAGMENT_SHADER, k::k_surface_frag, ""}});
  // the CPU strand path: where GL is a software renderer unless the scene says which
  const auto* renderer_name = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const std::string gl_renderer = renderer_name ? renderer_name : "";
  const bool software = gl_renderer.find("llvmpipe") != std::string::npos ||
                        gl_renderer.find("softpipe") != std::string::npos;
  cpu_strands = d.strand_raster == RenderDesc::StrandRaster::Cpu ||
                (d.strand_raster == RenderDesc::StrandRaster::Auto && software);
  // GL's strand lines (not needed when the CPU draws the strands)
  const char* opaque_fs = "#define STRAND_OPAQUE\n";
  for (int masked = 0; masked < 2 && !cpu_strands; ++masked) {
    const char* fs = masked ? "" : opaque_fs;
    strand_lines[masked] = linkProgram("strand", {S{GL_VERTEX_SHADER, k::k_strand_vert, ""},
                                                  S{GL_FRAGMENT_SHADER, k::k_strand_frag, fs}});
    if (d.strand_width_px > 1.0f)
      strand_ribbons[masked] =
          linkProgram("strand ribbons", {S{GL_VERTEX_SHADER, k::k_strand_vert, ""},
                                         S{GL_GEOMETRY_SHADER, k::k_strand_geom, ""},
                                         S{GL_FRAGMENT_SHADER, k::k_strand_frag, fs}});
  }
  const char* shadow_vs = "#define SHADOW_PASS\n";
  // the opacity pass writes one output per array slice of the maps (four layers each)
  const std::string slices = "#define OPACITY_SLICES " +
                             std::to_string(OpacityShadowMap::slicesFor(d.shadow_layers)) + "\n";
  const std::string surface_fs = slices + "#define SURFACE\n";
  shadow_head =
      linkProgram("head shadow", {S{GL_VERTEX_SHADER, k::k_head_vert, shadow_vs},
                                  S{GL_FRAGMENT_SHADER, k::k_opacity_frag, slices.c_str()}});
  shadow_surface =
      linkProgram("surface shadow", {S{GL_VERTEX_SHADER, k::k_surface_vert, shadow_vs},
                                     S{GL_FRAGMENT_SHADER, k::k_opacity_frag, surface_fs.c_str()}});

  // framebuffers
  glCreateFramebuffers(1, &msaa_fbo);
  glCreateRenderbuffers(1, &msaa_color);
  glCreateRenderbuffers(1, &msaa_depth);
  glNamedRenderbufferStorageMultisample(msaa_color, samples > 1 ? samples : 0, GL_RGBA8, w, h);
  glNamedRenderbufferStorageMultisample(msaa_depth, samples > 1 ? samples : 0, GL_DEPTH_COMPONENT24,
                                        w, h);
  glNamedFramebufferRenderbuffer(msaa_fbo, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaa_color);
  glNamedFramebufferRenderbuffer(msaa_fbo, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msaa_depth);
  if (glCheckNamedFramebufferStatus(msaa_fbo, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw RenderError("main framebuffer " + std::to_string(w) + "x" + std::to_string(h) + " with " +
                      std::to_string(samples) + " samples is incomplete");
  glCreateFramebuffers(1, &resolve_fbo);
  glCreateTextures(GL_TEXTURE_2D, 1, &resolve_tex);
  glTextureStorage2D(resolve_tex, 1, GL_RGBA8, w, h);
  glTextureParameteri(resolve_tex, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTextureParameteri(resolve_tex, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glNamedFramebufferTexture(resolve_fbo, GL_COLOR_ATTACHMENT0, resolve_tex, 0);
  if (cpu_strands) {
    // the depth the CPU strands are tested against, resolved (one sample) beside the colour
    glCreateTextures(GL_TEXTURE_2D, 1, &resolve_depth);
    glTextureStorage2D(resolve_depth, 1, GL_DEPTH_COMPONENT24, w, h);
    glNamedFramebufferTexture(resolve_fbo, GL_DEPTH_ATTACHMENT, resolve_depth, 0);
  }
  if (glCheckNamedFramebufferStatus(resolve_fbo, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw RenderError("resolve framebuffer is incomplete");
  if (d.motion_blur_subframes > 1) {
    glCreateFramebuffers(1, &accum_fbo);
    glCreateTextures(GL_TEXTURE_2D, 1, &accum_tex);
    glTextureStorage2D(accum_tex, 1, GL_RGBA16F, w, h);
    glNamedFramebufferTexture(accum_fbo, GL_COLOR_ATTACHMENT0, accum_tex, 0);
    if (glCheckNamedFramebufferStatus(accum_fbo, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw RenderError("motion-blur framebuffer is incomplete");
  }
  if (d.shadows) shadow.create(d.shadow_map_size, d.shadow_layers);

  // the strand texture of strips and clusters, mipmapped
  const StrandTexture t = makeStrandTexture();
  strand_tex_mean_alpha = std::max(t.mean_alpha, 1e-3f);
  strand_tex_strands = t.strands;
  glCreateTextures(GL_TEXTURE_2D, 1, &strand_tex);
  const int levels = 1 + static_cast<int>(std::log2(std::max(t.width, t.height)));
  glTextureStorage2D(strand_tex, levels, GL_RGBA8, t.width, t.height);
  glTextureSubImage2D(strand_tex, 0, 0, 0, t.width, t.height, GL_RGBA, GL_UNSIGNED_BYTE,
                      t.rgba.data());
  glGenerateTextureMipmap(strand_tex);
  glTextureParameteri(strand_tex, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTextureParameteri(strand_tex, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTextureParameteri(strand_tex, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTextureParameteri(strand_tex, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);

  glCreateBuffers(1, &ubo);
  glNamedBufferData(ubo, sizeof(FrameBlock), nullptr, GL_DYNAMIC_DRAW);

  // vertex arrays: one float stream per coordinate (the geometry's own arrays)
  glCreateVertexArrays(1, &strand_vao);
  glCreateVertexArrays(1, &surface_vao);
  glCreateVertexArrays(1, &head_vao);
  glCreateVertexArrays(1, &empty_vao);
  for (GLuint vao : {strand_vao, surface_vao}) {
    for (GLuint a = 0; a < 7; ++a) {
      glEnableVertexArrayAttrib(vao, a);
      glVertexArrayAttribBinding(vao, a, a);
      if (a < 6)
        glVertexArrayAttribFormat(vao, a, 1, GL_FLOAT, GL_FALSE, 0);
      else
        glVertexArrayAttribIFormat(vao, a, 1, GL_UNSIGNED_INT, 0);
    }
  }
  glEnableVertexArrayAttrib(surface_vao, 7);
  glVertexArrayAttribBinding(surface_vao, 7, 7);
  glVertexArrayAttribFormat(surface_vao, 7, 2, GL_FLOAT, GL_FALSE, 0);
  for (GLuint a = 0; a < 2; ++a) {
    glEnableVertexArrayAttrib(head_vao, a);
    glVertexArrayAttribBinding(head_vao, a, 0);
    glVertexArrayAttribFormat(head_vao, a, 3, GL_FLOAT, GL_FALSE, a * 3 * sizeof(float));
  }
  if (glGetError() != GL_NO_ERROR) throw RenderError("OpenGL error while creating the renderer");
}

void GlRenderer::Impl::destroy() {
  for (GLuint* p : {&background, &accumulate, &head, &surface, &strand_lines[0], &strand_lines[1],
                    &strand_ribbons[0], &strand_ribbons[1], &shadow_head, &shadow_surface})
    if (*p) glDeleteProgram(*p);
  for (GLuint* p : {&msaa_fbo, &resolve_fbo, &accum_fbo})
    if (*p) glDeleteFramebuffers(1, p);
  for (GLuint* p : {&msaa_color, &msaa_depth})
    if (*p) glDeleteRenderbuffers(1, p);
  for (GLuint* p : {&resolve_tex, &accum_tex, &strand_tex, &resolve_depth})
    if (*p) glDeleteTextures(1, p);
  for (GLuint* p : {&strand_vao, &surface_vao, &head_vao, &empty_vao})
    if (*p) glDeleteVertexArrays(1, p);
  if (ubo) glDeleteBuffers(1, &ubo);
  for (Buffer& b : strand_xyz) b.destroy();
  for (Buffer& b : surface_xyz) b.destroy();
  for (Buffer* b : {&strand_curve, &strand_index, &surface_piece, &surface_uv, &surface_index,
                    &curve_ssbo, &piece_ssbo, &head_vertices, &head_index})
    b->destroy();
  shadow.destroy();
}

// index and id buffers: rebuilt only when the curves' or pieces' layout changed (a
// section changed level or subdivision depth)
void GlRenderer::Impl::uploadLayout(const DrawList& list) {
  const lod::HairGeometry& g = *list.geometry;
  if (g.curve_first != curve_first_built) {
    const int nc = g.curveCount();
    // the curve of every point (GL's strand lines only: the CPU strand path does not upload
    // the strands)
    if (!cpu_strands) {
      scratch_u32.resize(g.strandPointCount());
      for (int c = 0; c < nc; ++c)
        std::fill(scratch_u32.begin() + g.curve_first[c],
                  scratch_u32.begin() + g.curve_first[c + 1], static_cast<std::uint32_t>(c));
      strand_curve.upload(scratch_u32);
    }
    // main pass: every segment; the shadow pass: every s-th point, s ≥ 2 the largest power
    // of two that leaves shadow_segments segments (at depth d ≥ 1 and 20 nodes, every node:
    // the subdivision interpolates them): the opacity maps are smooth across a texel, and
    // the CPU's cost for them goes by texels crossed
    scratch_u32.clear();
    shadow_pairs.clear();
    curve_index_first.resize(static_cast<std::size_t>(nc) + 1);
    curve_shadow_first.resize(static_cast<std::size_t>(nc) + 1);
    for (int c = 0; c < nc; ++c) {
      curve_index_first[c] = static_cast<int>(scratch_u32.size());
      curve_shadow_first[c] = static_cast<int>(shadow_pairs.size() / 2);
      const std::uint32_t a = static_cast<std::uint32_t>(g.curve_first[c]);
      const std::uint32_t b = static_cast<std::uint32_t>(g.curve_first[c + 1]);
      if (b - a < 2) continue;
      if (use_lines_list) {
        for (std::uint32_t k = a; k + 1 < b; ++k) {
          scratch_u32.push_back(k);
          scratch_u32.push_back(k + 1);
        }
      } else {
        for (std::uint32_t k = a; k < b; ++k) scratch_u32.push_back(k);
        scratch_u32.push_back(kRestart);
      }
      std::uint32_t s = 2;
      while ((b - a - 1) / (2 * s) >= static_cast<std::uint32_t>(shadow_segments)) s *= 2;
      for (std::uint32_t k = a; k + 1 < b; k += s) {
        shadow_pairs.push_back(k);
        shadow_pairs.push_back(std::min(k + s, b - 1));
      }
    }
    curve_index_first[nc] = static_cast<int>(scratch_u32.size());
    curve_shadow_first[nc] = static_cast<int>(shadow_pairs.size() / 2);
    if (!cpu_strands) strand_index.upload(scratch_u32);
    strand_index_count = static_cast<int>(scratch_u32.size());
    curve_first_built = g.curve_first;
  }
  bool same = pieces_built.size() == g.surfaces.size();
  for (std::size_t i = 0; same && i < g.surfaces.size(); ++i)
    same = pieces_built[i].first == g.surfaces[i].table &&
           pieces_built[i].second == g.surfaces[i].first_vertex;
  if (!same) {
    const int nv = g.surfaceVertexCount();
    scratch_u32.resize(nv);
    scratch_f.resize(2 * static_cast<std::size_t>(nv));
    scratch_u32b.clear();
    pieces_built.resize(g.surfaces.size());
    piece_index_first.resize(g.surfaces.size() + 1);
    for (std::size_t i = 0; i < g.surfaces.size(); ++i) {
      const lod::SurfacePiece& p = g.surfaces[i];
      const geom::SurfaceTable& t = *p.table;
      for (int k = 0; k < t.vertexCount(); ++k) {
        scratch_u32[p.first_vertex + k] = static_cast<std::uint32_t>(i);
        scratch_f[2 * (p.first_vertex + k)] = t.u[k];
        scratch_f[2 * (p.first_vertex + k) + 1] = t.v[k];
      }
      piece_index_first[i] = static_cast<int>(scratch_u32b.size());
      for (std::uint32_t v : t.triangles)
        scratch_u32b.push_back(v + static_cast<std::uint32_t>(p.first_vertex));
      pieces_built[i] = {p.table, p.first_vertex};
    }
    surface_piece.upload(scratch_u32);
    surface_uv.upload(scratch_f);
    piece_index_first.back() = static_cast<int>(scratch_u32b.size());
    surface_index.upload(scratch_u32b);
    surface_index_count = static_cast<int>(scratch_u32b.size());
  }
}

void GlRenderer::Impl::uploadHead(const TriangleMesh* mesh) {
  if (mesh == head_mesh) return;
  head_mesh = mesh;
  head_index_count = 0;
  if (!mesh || mesh->triangleCount() == 0) return;
  TriangleMesh m = *mesh;  // once per mesh: normals if the mesh has none
  if (m.normals.size() != m.positions.size()) m.computeNormals();
  scratch_f.resize(6 * static_cast<std::size_t>(m.vertexCount()));
  for (int i = 0; i < m.vertexCount(); ++i) {
    for (int a = 0; a < 3; ++a) {
      scratch_f[6 * i + a] = m.positions[i][a];
      scratch_f[6 * i + 3 + a] = m.normals[i][a];
    }
  }
  head_vertices.upload(scratch_f);
  scratch_u32.resize(3 * static_cast<std::size_t>(m.triangleCount()));
  for (int t = 0; t < m.triangleCount(); ++t)
    for (int a = 0; a < 3; ++a)
      scratch_u32[3 * t + a] = static_cast<std::uint32_t>(m.triangles[t][a]);
  head_index.upload(scratch_u32);
  head_index_count = static_cast<int>(scratch_u32.size());
  glVertexArrayVertexBuffer(head_vao, 0, head_vertices.id, 0, 6 * sizeof(float));
  glVertexArrayElementBuffer(head_vao, head_index.id);
}

void GlRenderer::Impl::uploadFrame(const DrawList& list, const Eigen::Matrix4f& light) {
  const lod::HairGeometry& g = *list.geometry;
  // positions and tangents, straight from the geometry's arrays (the strands' only for GL's
  // strand lines: the CPU strand path reads the geometry itself)
  const std::vector<float>* sp[6] = {&g.px, &g.py, &g.pz, &g.tx, &g.ty, &g.tz};
  const std::vector<float>* ss[6] = {&g.sx, &g.sy, &g.sz, &g.stx, &g.sty, &g.stz};
  for (int a = 0; a < 6; ++a) {
    if (!cpu_strands) strand_xyz[a].upload(*sp[a]);
    surface_xyz[a].upload(*ss[a]);
  }
  // per curve and per piece records
  const int nc = g.curveCount();
  curves.resize(nc);
  for (int c = 0; c < nc; ++c)
    curves[c] = {list.curve_brightness[c], list.curve_alpha[c], list.curve_flags[c],
                 static_cast<std::uint32_t>(g.curve_first[c]),
                 static_cast<std::uint32_t>(g.curve_first[c + 1] - g.curve_first[c])};
  curve_ssbo.upload(curves);
  // curves that cover every sample (opaque) or need a coverage mask; tubes and strips
  const float coverage = std::min(desc.strand_width_px, 1.0f);
  for (int m = 0; m < 2; ++m) {
    strand_runs[m].clear();
    surface_runs[m].clear();
  }
  for (int c = 0; c < nc; ++c)
    strand_runs[list.curve_alpha[c] * coverage < 1.0f].add(
        curve_index_first[c], curve_index_first[c + 1] - curve_index_first[c]);
  for (std::size_t i = 0; i < g.surfaces.size(); ++i)
    surface_runs[g.surfaces[i].level == Level::Cluster].add(
        piece_index_first[i], piece_index_first[i + 1] - piece_index_first[i]);
  const int np = list.pieceCount();
  pieces.resize(np);
  const float texel = desc.shadows ? shadow.texelSize() : 0.0f;
  // opacity added per texel crossed, scaled with the map's size so that the shadows do not
  // depend on it (a texel twice as wide is crossed by twice as many strands)
  const float strand_opacity = desc.strand_opacity * (desc.shadows ? shadow.opacityScale() : 1.0f);
  for (int i = 0; i < np; ++i) {
    const float strands = list.piece_strands[i];
    const bool tube = list.piece_sides[i] > 1;
    // strands shown across: a tube shows its strands around it (a whole number of tiles,
    // so its seam does not show), a strip across it
    float repeat = strands * desc.surface_strand_density / static_cast<float>(strand_tex_strands);
    repeat = tube ? std::max(1.0f, std::round(repeat)) : std::max(repeat, 0.05f);
    // each strand of the piece would add strand_opacity to the texels along its line; the
    // piece spreads that over its width and over the surfaces a ray crosses
    const float opacity = strand_opacity * strands * texel /
                          (static_cast<float>(list.piece_sides[i]) * list.piece_width[i]) /
                          strand_tex_mean_alpha;
    pieces[i] = {list.piece_alpha[i], list.piece_flags[i], opacity, repeat};
  }
  piece_ssbo.upload(pieces);

  // the frame's uniforms
  FrameBlock& f = frame;
  put(f.view_proj, viewProjection(list.camera));
  put(f.light_view_proj, light);
  Eigen::Matrix4f hm = Eigen::Matrix4f::Identity();
  hm.topLeftCorner<3, 3>() = list.head_rotation;
  hm.topRightCorner<3, 1>() = list.head_translation;
  put(f.head_model, hm);
  put(f.camera_pos, list.camera.position, 1.0f);
  put(f.key_dir, list.key.direction);
  put(f.key_color, list.key.color);
  put(f.fill_dir, list.fill.direction);
  put(f.fill_color, list.fill.color);
  put(f.root_color, list.root_color, list.ambient);
  put(f.tip_color, list.tip_color);
  put(f.head_color, list.head_color);
  put(f.bg_top, list.background_top);
  put(f.bg_bottom, list.background_bottom);
  f.spec[0] = desc.specular;
  f.spec[1] = desc.specular_secondary;
  f.spec[2] = desc.shininess;
  f.spec[3] = desc.shininess_secondary;
  f.params[0] = desc.highlight_shift;
  f.params[1] = strand_opacity;
  f.params[2] = desc.shadows ? 1.0f : 0.0f;
  f.params[3] = 5.0f;  // the head: transmittance e^-5 behind it
  f.shadow[0] = static_cast<float>(desc.shadows ? shadow.layers() : 1);
  f.shadow[1] = texel;
  f.shadow[2] = 0.5f;  // half a layer: a fragment does not shadow itself
  f.shadow[3] = desc.surface_strand_density;
  f.view[0] = static_cast<float>(width);
  f.view[1] = static_cast<float>(height);
  f.view[2] = desc.strand_width_px;
  f.view[3] = static_cast<float>(samples);
  f.misc[0] = list.overlay ? 1.0f : 0.0f;
  f.misc[1] = std::min(desc.strand_width_px, 1.0f);
  f.deep[0] = static_cast<float>(desc.shadows ? shadow.size() : 1);
  // the head casts from this far behind its surface (as a share of the layers' depth): the
  // hair lying on the lit scalp, a few mm in front of it, shares a layer with it otherwise
  f.deep[1] = desc.shadows ? kHeadCasterOffset / std::max(shadow.depthRange(), 1e-3f) : 0.0f;
  glNamedBufferSubData(ubo, 0, sizeof(FrameBlock), &f);

  // bind every stream
  for (GLuint a = 0; a < 6; ++a) {
    glVertexArrayVertexBuffer(strand_vao, a, strand_xyz[a].id, 0, sizeof(float));
    glVertexArrayVertexBuffer(surface_vao, a, surface_xyz[a].id, 0, sizeof(float));
  }
  glVertexArrayVertexBuffer(strand_vao, 6, strand_curve.id, 0, sizeof(std::uint32_t));
  glVertexArrayVertexBuffer(surface_vao, 6, surface_piece.id, 0, sizeof(std::uint32_t));
  glVertexArrayVertexBuffer(surface_vao, 7, surface_uv.id, 0, 2 * sizeof(float));
  glVertexArrayElementBuffer(surface_vao, surface_index.id);
  glBindBufferBase(GL_UNIFORM_BUFFER, 0, ubo);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, curve_ssbo.id);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, piece_ssbo.id);
}

void GlRenderer::Impl::drawShadowPass(const DrawList& list) {
  // the strands on the CPU (each segment adds its curve's opacity, cross-fades weighting
  // it), then the head and the surfaces drawn additively on top
  const int nc = list.geometry->curveCount();
  const bool strands = !shadow_pairs.empty() && nc > 0;
  if (strands) {
    shadow_opacity.resize(shadow_pairs.size() / 2);
    const float strand_opacity = frame.params[1];
    for (int c = 0; c < nc; ++c)
      std::fill(shadow_opacity.begin() + curve_shadow_first[c],
                shadow_opacity.begin() + curve_shadow_first[c + 1],
                strand_opacity * list.curve_alpha[c]);
    shadow.addStrands(*list.geometry, shadow_pairs, shadow_opacity);
  }
  shadow.beginPass(!strands);
  glDisable(GL_DEPTH_TEST);
  glDepthMask(GL_FALSE);
  glEnable(GL_DEPTH_CLAMP);  // casters nearer the light than the hair count in every layer
  glEnable(GL_BLEND);
  glBlendFunc(GL_ONE, GL_ONE);
  glDisable(GL_MULTISAMPLE);
  glBindTextureUnit(1, strand_tex);
  glBindTextureUnit(3, shadow.startTexture());
  if (list.head && head_index_count > 0) {
    glUseProgram(shadow_head);
    glBindVertexArray(head_vao);
    glDrawElements(GL_TRIANGLES, head_index_count, GL_UNSIGNED_INT, nullptr);
  }
  if (surface_index_count > 0) {
    glUseProgram(shadow_surface);
    glBindVertexArray(surface_vao);
    glDrawElements(GL_TRIANGLES, surface_index_count, GL_UNSIGNED_INT, nullptr);
  }
  glDisable(GL_BLEND);
  glDisable(GL_DEPTH_CLAMP);
}

void GlRenderer::Impl::drawMainPass(const DrawList& list) {
  glBindFramebuffer(GL_FRAMEBUFFER, msaa_fbo);
  glViewport(0, 0, width, height);
  if (samples > 1)
    glEnable(GL_MULTISAMPLE);
  else
    glDisable(GL_MULTISAMPLE);
  glDepthMask(GL_TRUE);
  glClear(GL_DEPTH_BUFFER_BIT);
  if (desc.shadows) {
    glBindTextureUnit(0, shadow.texture());
    glBindTextureUnit(3, shadow.startTexture());
  }
  glBindTextureUnit(1, strand_tex);
  // background (no depth), then the coverage-masked and opaque geometry
  glDisable(GL_DEPTH_TEST);
  glUseProgram(background);
  glBindVertexArray(empty_vao);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  if (surface_index_count > 0) {
    glUseProgram(surface);
    glBindVertexArray(surface_vao);
    // strips are seen from both sides; a tube's far wall is culled (its near wall covers
    // for both, surface.frag), which halves the layers of fragments the tubes cost
    surface_runs[0].draw(GL_TRIANGLES);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    surface_runs[1].draw(GL_TRIANGLES);
    glDisable(GL_CULL_FACE);
  }
  if (strand_index_count > 0 && !cpu_strands) {
    const bool ribbons = strand_ribbons[0] != 0;
    const GLenum mode = use_lines_list || ribbons ? GL_LINES : GL_LINE_STRIP;
    glBindVertexArray(strand_vao);
    glVertexArrayElementBuffer(strand_vao, strand_index.id);
    if (mode == GL_LINE_STRIP) glEnable(GL_PRIMITIVE_RESTART_FIXED_INDEX);
    // opaque curves first, then the coverage-masked ones (fading, thinner than a pixel)
    for (int m = 0; m < 2; ++m) {
      if (strand_runs[m].empty()) continue;
      glUseProgram(ribbons ? strand_ribbons[m] : strand_lines[m]);
      strand_runs[m].draw(mode);
    }
    if (mode == GL_LINE_STRIP) glDisable(GL_PRIMITIVE_RESTART_FIXED_INDEX);
  }
  // the head last: it is opaque and its shader discards nothing, so where the hair in
  // front already covers a pixel's samples its fragments fail the early depth test
  if (list.head && head_index_count > 0) {
    glUseProgram(head);
    glBindVertexArray(head_vao);
    glDrawElements(GL_TRIANGLES, head_index_count, GL_UNSIGNED_INT, nullptr);
  }
  timings.surface_triangles += surface_index_count / 3;
  if (cpu_strands) return;  // drawCpuStrands counts its own
  timings.strand_segments +=
      use_lines_list ? strand_index_count / 2 : strand_index_count - list.geometry->curveCount();
}

void GlRenderer::Impl::resolve() {
  glBlitNamedFramebuffer(msaa_fbo, resolve_fbo, 0, 0, width, height, 0, 0, width, height,
                         GL_COLOR_BUFFER_BIT, GL_NEAREST);
}

void GlRenderer::Impl::drawCpuStrands(const DrawList& list) {
  const lod::HairGeometry& g = *list.geometry;
  const int np = g.strandPointCount(), nc = g.curveCount();
  cpu_image = np > 0;
  if (!cpu_image) return;  // nothing to draw: the image stays GL's
  // every point shaded as strand.vert shades it, with the opacity maps as the shadow pass
  // left them (the head and the surfaces drawn into them by GL), and put in window
  // coordinates
  shading_curves.resize(static_cast<std::size_t>(nc));
  for (int c = 0; c < nc; ++c)
    shading_curves[c] = {list.curve_brightness[c], list.curve_flags[c], g.curve_first[c],
                         g.curve_first[c + 1] - g.curve_first[c]};
  const OpacityMapsView maps = desc.shadows ? shadow.readBack() : OpacityMapsView{};
  shadeStrandPoints(frame, maps, g.px.data(), g.py.data(), g.pz.data(), g.tx.data(), g.ty.data(),
                    g.tz.data(), shading_curves, np, point_colors);
  projectToWindow(viewProjection(list.camera), g.px.data(), g.py.data(), g.pz.data(),
                  static_cast<std::size_t>(np), width, height, raster_points);
  // what GL drew, with its depth (one sample of each pixel's)
  glBlitNamedFramebuffer(msaa_fbo, resolve_fbo, 0, 0, width, height, 0, 0, width, height,
                         GL_DEPTH_BUFFER_BIT, GL_NEAREST);
  readColor(resolve_fbo);
  frame_depth.resize(static_cast<std::size_t>(width) * height);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, resolve_fbo);
  glReadPixels(0, 0, width, height, GL_DEPTH_COMPONENT, GL_FLOAT, frame_depth.data());
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  raster_curves.resize(static_cast<std::size_t>(nc));
  const float coverage = std::min(desc.strand_width_px, 1.0f);
  for (int c = 0; c < nc; ++c)
    raster_curves[c] = {g.curve_first[c], g.curve_first[c + 1] - g.curve_first[c],
                        list.curve_alpha[c] * coverage, (list.curve_flags[c] & kFlagFadingOut) != 0,
                        static_cast<std::uint32_t>(c) & 63u};
  rasterizer.draw(raster_points.data(), point_colors.data(), raster_curves, width, height, samples,
                  desc.strand_width_px, frame_rgba.data(), frame_depth.data());
  timings.strand_segments += rasterizer.segments();
  // motion blur accumulates the resolved image on GL
  if (accumulating)
    glTextureSubImage2D(resolve_tex, 0, 0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE,
                        frame_rgba.data());
}

void GlRenderer::Impl::drawSubframe(const DrawList& list) {
  if (!list.geometry) throw RenderError("draw list without geometry");
  auto t0 = Clock::now();
  uploadHead(list.head);
  uploadLayout(list);
  const Eigen::Matrix4f light =
      desc.shadows ? shadow.fit(list) : Eigen::Matrix4f(Eigen::Matrix4f::Identity());
  if (desc.shadows) shadow.buildStart(*list.geometry, light);
  uploadFrame(list, light);
  sync();
  timings.upload_ms += msSince(t0);
  t0 = Clock::now();
  if (desc.shadows) drawShadowPass(list);
  sync();
  timings.shadow_ms += msSince(t0);
  t0 = Clock::now();
  drawMainPass(list);
  sync();
  timings.draw_ms += msSince(t0);
  t0 = Clock::now();
  resolve();
  sync();
  timings.resolve_ms += msSince(t0);
  if (cpu_strands) {
    t0 = Clock::now();
    drawCpuStrands(list);
    timings.strand_raster_ms += msSince(t0);
  }
}

void GlRenderer::Impl::readColor(GLuint fbo) {
  frame_rgba.resize(static_cast<std::size_t>(width) * height * 4);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, frame_rgba.data());
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
}

void GlRenderer::Impl::readBack(GLuint fbo, Image& out) {
  const auto t0 = Clock::now();
  // fbo 0: frame_rgba already holds the frame (the CPU strands drew into it)
  if (fbo) readColor(fbo);
  // GL's rows run bottom-up; images top-down
  out.width = width;
  out.height = height;
  out.rgb.resize(static_cast<std::size_t>(width) * height * 3);
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* src =
        frame_rgba.data() + static_cast<std::size_t>(height - 1 - y) * width * 4;
    std::uint8_t* dst = out.rgb.data() + static_cast<std::size_t>(y) * width * 3;
    for (int x = 0; x < width; ++x) {
      dst[3 * x] = src[4 * x];
      dst[3 * x + 1] = src[4 * x + 1];
      dst[3 * x + 2] = src[4 * x + 2];
    }
  }
  if (glGetError() != GL_NO_ERROR) throw RenderError("OpenGL error while rendering a frame");
  timings.readback_ms += msSince(t0);
}

GlRenderer::GlRenderer(GlContext& context, const RenderDesc& desc, int width, int height)
    : impl_(std::make_unique<Impl>()) {
  context.makeCurrent();
  try {
    impl_->init(width, height, desc);
  } catch (...) {
    impl_->destroy();
    throw;
  }
}

GlRenderer::~GlRenderer() {
  impl_->destroy();
}

void GlRenderer::render(const DrawList& list, Image& out) {
  impl_->timings = RenderTimings{};
  impl_->accumulating = false;
  impl_->drawSubframe(list);
  impl_->readBack(impl_->cpu_image ? 0 : impl_->resolve_fbo, out);
}

void GlRenderer::beginFrame() {
  impl_->timings = RenderTimings{};
  impl_->accumulating = impl_->accum_fbo != 0;
  if (impl_->accumulating) {
    const float zero[4] = {0, 0, 0, 0};
    glClearNamedFramebufferfv(impl_->accum_fbo, GL_COLOR, 0, zero);
  }
}

void GlRenderer::addSubframe(const DrawList& list, float weight) {
  Impl& m = *impl_;
  m.drawSubframe(list);
  if (!m.accumulating) return;  // no accumulation target: the last sub-frame is the frame
  glBindFramebuffer(GL_FRAMEBUFFER, m.accum_fbo);
  glViewport(0, 0, m.width, m.height);
  glDisable(GL_DEPTH_TEST);
  glEnable(GL_BLEND);
  glBlendFunc(GL_ONE, GL_ONE);
  m.frame.misc[2] = weight;
  glNamedBufferSubData(m.ubo, 0, sizeof(FrameBlock), &m.frame);
  glUseProgram(m.accumulate);
  glBindTextureUnit(2, m.resolve_tex);
  glBindVertexArray(m.empty_vao);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glDisable(GL_BLEND);
}

void GlRenderer::finishFrame(Image& out) {
  Impl& m = *impl_;
  m.readBack(m.accumulating ? m.accum_fbo : m.cpu_image ? 0 : m.resolve_fbo, out);
  m.accumulating = false;
}

int GlRenderer::width() const {
  return impl_->width;
}
int GlRenderer::height() const {
  return impl_->height;
}
const RenderDesc& GlRenderer::desc() const {
  return impl_->desc;
}
bool GlRenderer::cpuStrands() const {
  return impl_->cpu_strands;
}
const RenderTimings& GlRenderer::timings() const {
  return impl_->timings;
}
void GlRenderer::setSynchronousTimings(bool on) {
  impl_->synchronous = on;
}

}  // namespace hairlod::render
