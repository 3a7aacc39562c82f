#include "render/gl_context.h"

// libepoxy only: adding <EGL/egl.h> next to it breaks the build (TOOLCHAIN.md)
#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <array>
#include <cstdlib>
#include <cstring>
#include <vector>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace hairlod::render {
namespace {

bool hasExtension(const char* list, const char* name) {
  if (!list) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)); p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

std::string eglErrorText(EGLint e) {
  switch (e) {
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    default:
      return "EGL error " + std::to_string(e);
  }
}

// an initialised display on a hardware device (not Mesa's software device), or none
EGLDisplay deviceDisplay(bool allow_software) {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!hasExtension(client, "EGL_EXT_device_enumeration") &&
      !hasExtension(client, "EGL_EXT_device_base"))
    return EGL_NO_DISPLAY;
  if (!hasExtension(client, "EGL_EXT_platform_device")) return EGL_NO_DISPLAY;
  std::array<EGLDeviceEXT, 16> devices{};
  EGLint count = 0;
  if (!eglQueryDevicesEXT(static_cast<EGLint>(devices.size()), devices.data(), &count))
    return EGL_NO_DISPLAY;
  for (EGLint i = 0; i < count; ++i) {
    const char* ext = eglQueryDeviceStringEXT(devices[i], EGL_EXTENSIONS);
    if (!allow_software && hasExtension(ext, "EGL_MESA_device_software")) continue;
    EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
    if (d == EGL_NO_DISPLAY) continue;
    EGLint major = 0, minor = 0;
    if (eglInitialize(d, &major, &minor)) return d;
  }
  return EGL_NO_DISPLAY;
}

EGLDisplay surfacelessDisplay() {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!hasExtension(client, "EGL_MESA_platform_surfaceless")) return EGL_NO_DISPLAY;
  // eglGetPlatformDisplayEXT: epoxy's eglGetPlatformDisplay aborts on Mesa (TOOLCHAIN.md)
  EGLDisplay d =
      eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (d == EGL_NO_DISPLAY) return d;
  EGLint major = 0, minor = 0;
  return eglInitialize(d, &major, &minor) ? d : EGL_NO_DISPLAY;
}

}  // namespace

void keepFreedMemoryForSoftwareGl() {
#if defined(__GLIBC__)
  // llvmpipe allocates its bins (tens of MB at a full-strand frame) each frame and frees
  // them at its end; with glibc's default 128 kB trim threshold the heap's top goes back
  // to the system every frame and the next one faults it in again (≈ 8000 page faults,
  // ~15 % of a close-up frame), and its larger buffers, mapped and unmapped, do the same.
  // Keep up to 256 MB of freed heap and map only blocks over 32 MB.
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
#endif
}

std::unique_ptr<GlContext> GlContext::create() {
  const char* force = std::getenv("HAIRLOD_EGL_PLATFORM");
  const std::string want = force ? force : "";
  if (!want.empty() && want != "device" && want != "surfaceless")
    throw RenderError("HAIRLOD_EGL_PLATFORM: expected device or surfaceless, got '" + want + "'");

  // the display: a hardware device first, then Mesa's surfaceless platform
  EGLDisplay display = EGL_NO_DISPLAY;
  std::string platform;
  if (want != "surfaceless") {
    display = deviceDisplay(/*allow_software=*/want == "device");
    if (display != EGL_NO_DISPLAY) platform = "device";
  }
  if (display == EGL_NO_DISPLAY && want != "device") {
    display = surfacelessDisplay();
    if (display != EGL_NO_DISPLAY) platform = "surfaceless";
  }
  if (display == EGL_NO_DISPLAY)
    throw RenderError("EGL: no display (neither a device nor Mesa's surfaceless platform): " +
                      eglErrorText(eglGetError()));

  // a 4.5 core context with no surface
  auto fail = [&](const std::string& what) -> RenderError {
    const std::string m = "EGL: " + what + ": " + eglErrorText(eglGetError());
    eglTerminate(display);
    return RenderError(m);
  };
  if (!eglBindAPI(EGL_OPENGL_API)) throw fail("cannot bind the OpenGL API");
  const EGLint config_attribs[] = {EGL_SURFACE_TYPE,
                                   EGL_PBUFFER_BIT,
                                   EGL_RENDERABLE_TYPE,
                                   EGL_OPENGL_BIT,
                                   EGL_RED_SIZE,
                                   8,
                                   EGL_GREEN_SIZE,
                                   8,
                                   EGL_BLUE_SIZE,
                                   8,
                                   EGL_NONE};
  EGLConfig config = nullptr;
  EGLint configs = 0;
  if (!eglChooseConfig(display, config_attribs, &config, 1, &configs) || configs < 1) {
    // surfaceless contexts need no surface type; some drivers list none with pbuffers
    const EGLint any[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    if (!eglChooseConfig(display, any, &config, 1, &configs) || configs < 1)
      throw fail("no OpenGL config");
  }
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                    4,
                                    EGL_CONTEXT_MINOR_VERSION,
                                    5,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                    EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                    EGL_NONE};
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, context_attribs);
  if (context == EGL_NO_CONTEXT) throw fail("cannot create an OpenGL 4.5 core context");
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    eglDestroyContext(display, context);
    throw fail("cannot make the context current without a surface");
  }

  std::unique_ptr<GlContext> c(new GlContext());
  c->display_ = display;
  c->context_ = context;
  c->platform_ = platform;
  const auto str = [](GLenum e) {
    const auto* s = reinterpret_cast<const char*>(glGetString(e));
    return std::string(s ? s : "?");
  };
  c->renderer_ = str(GL_RENDERER);
  c->version_ = str(GL_VERSION);
  if (epoxy_gl_version() < 45)
    throw RenderError("OpenGL 4.5 is needed, the context gives " + c->version_ + " (" +
                      c->renderer_ + ")");
  return c;
}

void GlContext::makeCurrent() {
  eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_);
}

GlContext::~GlContext() {
  if (!display_) return;
  eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  if (context_) eglDestroyContext(display_, context_);
  // the display is left initialised: EGL hands every caller the same display handle, and
  // terminating it would break another context of this process on the same platform
}

}  // namespace hairlod::render
