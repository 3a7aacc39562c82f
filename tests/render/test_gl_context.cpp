// Headless context creation (EGL, no display server).

#include <gtest/gtest.h>

#include <epoxy/gl.h>

#include "render/gl_context.h"
#include "render_fixture.h"

namespace hairlod::render {
namespace {

TEST(GlContext, HeadlessCoreProfile45) {
  GlContext* c = testContext();
  if (!c) GTEST_SKIP() << "no EGL display: " << testContextError();
  EXPECT_TRUE(c->platform() == "surfaceless" || c->platform() == "device") << c->platform();
  GLint major = 0, minor = 0, profile = 0, samples = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  glGetIntegerv(GL_CONTEXT_PROFILE_MASK, &profile);
  glGetIntegerv(GL_MAX_SAMPLES, &samples);
  EXPECT_GE(major * 10 + minor, 45) << c->version();
  EXPECT_TRUE(profile & GL_CONTEXT_CORE_PROFILE_BIT);
  EXPECT_GE(samples, 4);
  EXPECT_FALSE(c->renderer().empty());
}

}  // namespace
}  // namespace hairlod::render
