#pragma once
// What `hairlod run` and `hairlod render` share: the image size option, the frames folder
// (DIR/frames/frame_NNNN.png, each written atomically), the video (DIR/<name>.mp4 through
// ffmpeg) and the per-frame render timings.
//
// Faults: a folder that cannot be created or written stops the run with a one-line error.
// A video that cannot be made (ffmpeg missing, or failing) does not stop the frames: they
// are all written, and the error is raised at the end (finish), naming what failed.

#include <string>

#include "io/video_file.h"
#include "render/image.h"

namespace hairlod::app {

/// Parses "WxH" (both even, 16..16384: the video is yuv420p). Throws InputError naming
/// --size.
void parseSize(const std::string& text, int& width, int& height);

class FrameOutput {
 public:
  /// Creates DIR/frames (removing frame PNGs of an earlier run) and starts the video
  /// unless `video` is false.
  FrameOutput(const std::string& dir, const std::string& name, int width, int height, double fps,
              bool video);
  /// Writes frame `index` (1-based) as PNG and sends it to the video.
  void write(int index, const render::Image& image);
  /// Finishes the video; throws std::runtime_error if it could not be made.
  void finish();
  double pngMs() const { return png_ms_; }  // the last frame's PNG encode + write

 private:
  std::string dir_, frames_, video_path_, video_error_;
  io::VideoWriter video_;
  double png_ms_ = 0.0;
};

}  // namespace hairlod::app
