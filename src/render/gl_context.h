#pragma once
// An OpenGL 4.5 core context with no window and no display server, through EGL:
//  - the EGL device platform (eglQueryDevicesEXT) when a hardware device is there (a GPU
//    machine: the vendor's driver);
//  - else Mesa's surfaceless platform (llvmpipe on machines without a GPU).
// Rendering then goes into framebuffer objects (gl_renderer). The same backend serves the
// headless renderer and, later, the viewer (which makes its own GLFW context current).

#include <memory>
#include <stdexcept>
#include <string>

namespace hairlod::render {

/// What went wrong in the GL backend: no EGL display, no 4.5 context, a shader that does
/// not compile, an incomplete framebuffer. One line, naming what failed.
class RenderError : public std::runtime_error {
 public:
  explicit RenderError(const std::string& what) : std::runtime_error(what) {}
};

/// Sets glibc's allocator (process-wide, so the host decides; hairlod's tools do) to keep
/// freed memory rather than return it every frame: with llvmpipe that saves ~15 % of a
/// close-up frame in page faults. Does nothing on other C libraries.
void keepFreedMemoryForSoftwareGl();

class GlContext {
 public:
  /// Creates the context and makes it current on the calling thread. The platform is
  /// chosen as above; HAIRLOD_EGL_PLATFORM=surfaceless|device forces one. Throws
  /// RenderError with a one-line reason when no context can be made.
  static std::unique_ptr<GlContext> create();
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  void makeCurrent();
  const std::string& platform() const { return platform_; }  // "device" or "surfaceless"
  const std::string& renderer() const { return renderer_; }  // GL_RENDERER
  const std::string& version() const { return version_; }    // GL_VERSION

 private:
  GlContext() = default;
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
  std::string platform_, renderer_, version_;
};

}  // namespace hairlod::render
