#pragma once
// InputError: the one exception type for bad input. Its message is a complete one-line
// diagnostic "FILE: WHERE: what was expected" and the command line exits with status 2.

#include <stdexcept>
#include <string>

namespace hairlod {

class InputError : public std::runtime_error {
 public:
  /// file: the path (or "<scene>" for built-in data); where: a field path such as
  /// "hair.style.length" or "byte 132"; what: what was expected or found.
  InputError(const std::string& file, const std::string& where, const std::string& what)
      : std::runtime_error(file + ": " + where + ": " + what) {}
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace hairlod
