#pragma once
// MP4 through the ffmpeg program (libx264, yuv420p): raw RGB frames are piped to it. The
// video goes to a temporary name beside the target and is renamed into place when ffmpeg
// has finished cleanly, so a failed run never leaves a half-written file.

#include <cstdint>
#include <string>

namespace hairlod::io {

/// The full path of `program` found on PATH (as execvp would), or "" when it is not there.
std::string findProgram(const std::string& program);

class VideoWriter {
 public:
  VideoWriter() = default;
  ~VideoWriter();  // a writer not finished is abandoned: ffmpeg stopped, temporary removed
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  /// Starts ffmpeg writing `path` from frames of width × height (both even) at `fps`.
  /// Throws std::runtime_error with a one-line reason: ffmpeg not on PATH, odd size,
  /// cannot start it.
  void open(const std::string& path, int width, int height, double fps);
  /// Sends one frame (width·height·3 bytes, top row first). Throws std::runtime_error when
  /// ffmpeg has stopped.
  void write(const std::uint8_t* rgb);
  /// Closes the pipe, waits for ffmpeg and moves the video into place. Throws
  /// std::runtime_error (with ffmpeg's last line) when it failed.
  void finish();
  bool isOpen() const { return pid_ > 0; }

 private:
  void abandon();
  std::string path_, temp_, log_;
  int width_ = 0, height_ = 0;
  int fd_ = -1;
  long pid_ = -1;
};

}  // namespace hairlod::io
