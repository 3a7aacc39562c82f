#include "io/video_file.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

extern char** environ;

namespace hairlod::io {

std::string findProgram(const std::string& program) {
  if (program.find('/') != std::string::npos)
    return ::access(program.c_str(), X_OK) == 0 ? program : "";
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string p = (dir.empty() ? "." : dir) + "/" + program;
    struct stat st {};
    if (::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(p.c_str(), X_OK) == 0)
      return p;
  }
  return "";
}

VideoWriter::~VideoWriter() {
  abandon();
}

void VideoWriter::abandon() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (pid_ > 0) {
    ::kill(static_cast<pid_t>(pid_), SIGTERM);
    int status = 0;
    ::waitpid(static_cast<pid_t>(pid_), &status, 0);
  }
  pid_ = -1;
  if (!temp_.empty()) std::remove(temp_.c_str());
  if (!log_.empty()) std::remove(log_.c_str());
  temp_.clear();
  log_.clear();
}

void VideoWriter::open(const std::string& path, int width, int height, double fps) {
  abandon();
  if (width <= 0 || height <= 0 || width % 2 || height % 2)
    throw std::runtime_error(path + ": the video needs an even frame size (yuv420p), got " +
                             std::to_string(width) + "x" + std::to_string(height));
  const std::string ffmpeg = findProgram("ffmpeg");
  if (ffmpeg.empty())
    throw std::runtime_error(path + ": cannot write the video: ffmpeg is not on PATH");
  // a write to a dead ffmpeg must fail with EPIPE, not kill this process
  ::signal(SIGPIPE, SIG_IGN);
  path_ = path;
  width_ = width;
  height_ = height;
  const std::string stem = path + ".tmp-" + std::to_string(static_cast<long>(::getpid()));
  temp_ = stem + ".mp4";
  log_ = stem + ".log";
  int pipefd[2];
  if (::pipe2(pipefd, O_CLOEXEC) != 0)
    throw std::runtime_error(path + ": cannot start ffmpeg: " + std::strerror(errno));
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  char rate[32];
  std::snprintf(rate, sizeof rate, "%g", fps);
  std::vector<std::string> args = {
      ffmpeg,      "-nostdin",   "-hide_banner", "-loglevel", "error", "-y", "-f",       "rawvideo",
      "-pix_fmt",  "rgb24",      "-s",           size,        "-r",    rate, "-i",       "-",
      "-c:v",      "libx264",    "-preset",      "veryfast",  "-crf",  "18", "-pix_fmt", "yuv420p",
      "-movflags", "+faststart", "-f",           "mp4",       temp_};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipefd[0], STDIN_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log_.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  const int err = posix_spawn(&pid, ffmpeg.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipefd[0]);
  if (err != 0) {
    ::close(pipefd[1]);
    throw std::runtime_error(path + ": cannot start ffmpeg: " + std::strerror(err));
  }
  pid_ = pid;
  fd_ = pipefd[1];
}

void VideoWriter::write(const std::uint8_t* rgb) {
  if (fd_ < 0) throw std::runtime_error(path_ + ": the video is not open");
  std::size_t left = static_cast<std::size_t>(width_) * height_ * 3;
  const std::uint8_t* p = rgb;
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      abandon();
      throw std::runtime_error(path_ + ": ffmpeg stopped taking frames: " + why);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

void VideoWriter::finish() {
  if (pid_ <= 0) throw std::runtime_error(path_ + ": the video is not open");
  ::close(fd_);
  fd_ = -1;
  int status = 0;
  while (::waitpid(static_cast<pid_t>(pid_), &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ifstream log(log_);
    std::string line, last;
    while (std::getline(log, line))
      if (!line.empty()) last = line;
    const std::string reason = last.empty() ? "ffmpeg failed" : "ffmpeg: " + last;
    abandon();
    throw std::runtime_error(path_ + ": " + reason);
  }
  if (std::rename(temp_.c_str(), path_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    abandon();
    throw std::runtime_error(path_ + ": cannot move the video into place: " + why);
  }
  temp_.clear();
  abandon();  // removes the log
}

}  // namespace hairlod::io
