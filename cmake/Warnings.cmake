# hairlod_options: warnings as errors, optimisation flags and sanitizers for our own targets.
# The instruction-set baseline goes first on every command line, so that the dynamics
# kernel's own -march (src/sim/CMakeLists.txt) comes later and wins.
string(APPEND CMAKE_CXX_FLAGS " -march=${HAIRLOD_ARCH}")
add_library(hairlod_options INTERFACE)
target_compile_options(hairlod_options INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Wunused
  -Woverloaded-virtual -Wformat=2 -Werror -Wno-psabi
  # These two give -ffast-math speed for sqrt and branch-free maths with unchanged
  # IEEE results (TOOLCHAIN.md): g++ vectorizes sqrt only without errno/trap semantics.
  -fno-math-errno -fno-trapping-math)
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  target_compile_options(hairlod_options INTERFACE -O3)
endif()
if(HAIRLOD_SANITIZE)
  target_compile_options(hairlod_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=all)
  target_link_options(hairlod_options INTERFACE -fsanitize=address,undefined)
endif()
