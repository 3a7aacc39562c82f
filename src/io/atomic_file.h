#pragma once
// Atomic output: write to a temporary file beside the target, then rename it into place,
// so that a crash or an error never leaves a half-written file.

#include <string>
#include <string_view>

namespace hairlod::io {

/// Writes `bytes` to `path` atomically. Throws std::runtime_error with a one-line message
/// naming the path when the folder is not writable or the disk is full.
void writeFileAtomic(const std::string& path, std::string_view bytes);

/// Reads a whole file. Throws InputError("path", "open", ...) when it cannot be read.
/// Refuses files larger than max_bytes (default 2 GiB) rather than allocating for them
/// (InputError("path", "size", ...)).
std::string readFile(const std::string& path, std::size_t max_bytes = std::size_t{2} << 30);

}  // namespace hairlod::io
