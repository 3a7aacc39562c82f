#include "io/png_file.h"

#include <stb_image.h>
#include <stb_image_write.h>

#include <mutex>
#include <stdexcept>

#include "core/error.h"
#include "io/atomic_file.h"

namespace hairlod::io {
namespace {

void appendBytes(void* context, void* data, int size) {
  static_cast<std::string*>(context)->append(static_cast<const char*>(data),
                                             static_cast<std::size_t>(size));
}

// stb's compression level is a global: one encoder at a time sets and uses it
std::mutex g_png_mutex;

}  // namespace

std::string encodePng(const std::uint8_t* rgb, int width, int height, int compression) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("encodePng: empty image");
  std::string out;
  std::lock_guard<std::mutex> lock(g_png_mutex);
  stbi_write_png_compression_level = compression;
  if (!stbi_write_png_to_func(appendBytes, &out, width, height, 3, rgb, width * 3))
    throw std::runtime_error("PNG encoding failed");
  return out;
}

void writePngFile(const std::string& path, const std::uint8_t* rgb, int width, int height,
                  int compression) {
  writeFileAtomic(path, encodePng(rgb, width, height, compression));
}

RgbImage readPngFile(const std::string& path) {
  const std::string bytes = readFile(path, std::size_t{1} << 30);
  int w = 0, h = 0, channels = 0;
  stbi_uc* p = stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()),
                                     static_cast<int>(bytes.size()), &w, &h, &channels, 3);
  if (!p) throw InputError(path, "PNG", std::string("cannot decode: ") + stbi_failure_reason());
  RgbImage im;
  im.width = w;
  im.height = h;
  im.rgb.assign(p, p + static_cast<std::size_t>(w) * h * 3);
  stbi_image_free(p);
  return im;
}

}  // namespace hairlod::io
