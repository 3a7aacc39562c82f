#include "render_output.h"

#include <fmt/format.h>

#include <charconv>
#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "core/error.h"
#include "io/png_file.h"

namespace hairlod::app {

void parseSize(const std::string& text, int& width, int& height) {
  const auto x = text.find('x');
  const auto number = [&](std::size_t a, std::size_t b, int& out) {
    const char* first = text.data() + a;
    const char* last = text.data() + b;
    auto [p, ec] = std::from_chars(first, last, out);
    return ec == std::errc() && p == last && b > a;
  };
  int w = 0, h = 0;
  if (x == std::string::npos || !number(0, x, w) || !number(x + 1, text.size(), h))
    throw InputError("--size", text, "expected WIDTHxHEIGHT, e.g. 1280x720");
  if (w < 16 || h < 16 || w > 16384 || h > 16384)
    throw InputError("--size", text, "expected each side in [16, 16384] pixels");
  if (w % 2 || h % 2)
    throw InputError("--size", text,
                     "expected an even width and height (the MP4 is yuv420p, which halves both)");
  width = w;
  height = h;
}

FrameOutput::FrameOutput(const std::string& dir, const std::string& name, int width, int height,
                         double fps, bool video)
    : dir_(dir) {
  namespace fs = std::filesystem;
  const fs::path frames = fs::path(dir) / "frames";
  frames_ = frames.string();
  std::error_code ec;
  fs::create_directories(frames, ec);
  if (ec || !fs::is_directory(frames))
    throw std::runtime_error(frames_ + ": cannot create output folder: " +
                             (ec ? ec.message() : std::string("not a folder")));
  // frames of an earlier, longer run would otherwise sit beside this one's
  for (const auto& e : fs::directory_iterator(frames, ec)) {
    const std::string f = e.path().filename().string();
    if (f.rfind("frame_", 0) == 0 && e.path().extension() == ".png") fs::remove(e.path(), ec);
  }
  video_path_ = (fs::path(dir) / (name + ".mp4")).string();
  if (!video) return;
  try {
    video_.open(video_path_, width, height, fps);
  } catch (const std::exception& e) {
    video_error_ = e.what();  // the frames are still written; reported by finish()
  }
}

void FrameOutput::write(int index, const render::Image& image) {
  const auto t0 = std::chrono::steady_clock::now();
  // a fast zlib level: a 1280×720 frame at level 6 costs several times as long
  io::writePngFile(fmt::format("{}/frame_{:04d}.png", frames_, index), image.rgb.data(),
                   image.width, image.height, 2);
  png_ms_ =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (video_.isOpen()) {
    try {
      video_.write(image.rgb.data());
    } catch (const std::exception& e) {
      video_error_ = e.what();
    }
  }
}

void FrameOutput::finish() {
  if (video_.isOpen()) {
    try {
      video_.finish();
    } catch (const std::exception& e) {
      video_error_ = e.what();
    }
  }
  if (!video_error_.empty())
    throw std::runtime_error(video_error_ + " (the PNG frames are in " + frames_ + ")");
}

}  // namespace hairlod::app
