#include "io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "core/error.h"

namespace hairlod::io {

namespace {

// one counter per process, so two threads writing the same path never share a temporary
std::atomic<unsigned long> g_temp_counter{0};

std::string tempPathFor(const std::string& path) {
  return path + ".tmp-" + std::to_string(static_cast<long>(::getpid())) + "-" +
         std::to_string(g_temp_counter.fetch_add(1));
}

[[noreturn]] void throwWriteError(const std::string& path, int err) {
  throw std::runtime_error(path + ": cannot write: " + std::strerror(err));
}

// write all of `bytes` to fd, retrying short writes and interruptions; returns errno or 0
int writeAll(int fd, std::string_view bytes) {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (n == 0) return EIO;
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return 0;
}

}  // namespace

void writeFileAtomic(const std::string& path, std::string_view bytes) {
  const std::string temp = tempPathFor(path);

  // create the temporary beside the target (same file system, so rename is atomic)
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) throwWriteError(path, errno);

  // fill, flush to disk, close
  int err = writeAll(fd, bytes);
  if (err == 0 && ::fsync(fd) != 0) err = errno;
  if (::close(fd) != 0 && err == 0) err = errno;

  // move into place
  if (err == 0 && std::rename(temp.c_str(), path.c_str()) != 0) err = errno;
  if (err != 0) {
    ::unlink(temp.c_str());
    throwWriteError(path, err);
  }
}

std::string readFile(const std::string& path, std::size_t max_bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    throw InputError(path, "open", std::string("cannot read file: ") + std::strerror(errno));

  // closes fd on every exit path
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};

  // size before allocating
  struct stat st {};
  if (::fstat(fd, &st) != 0)
    throw InputError(path, "open", std::string("cannot read file: ") + std::strerror(errno));
  if (S_ISDIR(st.st_mode))
    throw InputError(path, "open", std::string("cannot read file: ") + std::strerror(EISDIR));
  const bool regular = S_ISREG(st.st_mode);
  const auto size = static_cast<unsigned long long>(regular ? st.st_size : 0);
  if (size > max_bytes)
    throw InputError(path, "size",
                     "file is " + std::to_string(size) + " bytes, more than the limit of " +
                         std::to_string(max_bytes));

  // read the bytes fstat promised, then whatever follows (a pipe, or a file that grew),
  // still held to max_bytes
  std::string out(static_cast<std::size_t>(size), '\0');
  std::size_t used = 0;
  char chunk[65536];
  for (;;) {
    const bool fill = used < out.size();
    const ssize_t n =
        fill ? ::read(fd, out.data() + used, out.size() - used) : ::read(fd, chunk, sizeof chunk);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(path, "read", std::string("cannot read file: ") + std::strerror(errno));
    }
    const auto got = static_cast<std::size_t>(n);
    if (!fill) {
      if (used + got > max_bytes)
        throw InputError(path, "size",
                         "file is more than the limit of " + std::to_string(max_bytes) + " bytes");
      out.append(chunk, got);
    }
    used += got;
  }
  out.resize(used);
  return out;
}

}  // namespace hairlod::io
