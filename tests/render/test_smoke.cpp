// temporary: writes a picture for a look
#include <gtest/gtest.h>

#include "io/png_file.h"
#include "render_fixture.h"

namespace hairlod::render {
TEST(Smoke, Picture) {
  if (!testContext()) GTEST_SKIP() << testContextError();
  for (auto [mode, name] :
       {std::pair{LodMode::Strands, "strands"}, std::pair{LodMode::Clusters, "clusters"},
        std::pair{LodMode::Strips, "strips"}}) {
    TinyScene t;
    prepare(t, tinySceneDesc(256), mode);
    Image im;
    renderTiny(t, im);
    io::writePngFile(std::string("/tmp/smoke_") + name + ".png", im.rgb.data(), im.width,
                     im.height);
  }
}
}  // namespace hairlod::render
