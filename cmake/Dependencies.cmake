# Every dependency is a Debian package installed by scripts/bootstrap.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(tinyobjloader REQUIRED)
if(HAIRLOD_BUILD_TESTS)
  find_package(GTest REQUIRED)
  find_package(fcl 0.7 REQUIRED)
  include(GoogleTest)
endif()
if(HAIRLOD_BUILD_BENCH AND NOT HAIRLOD_CORE_ONLY)
  find_package(benchmark REQUIRED)
endif()
# Debian's OpenSubdivConfig.cmake names a missing libosdCPU.a and there is no .pc file,
# so the Far library is found by hand (TOOLCHAIN.md).
find_path(OSD_INCLUDE_DIR opensubdiv/far/topologyRefiner.h REQUIRED)
find_library(OSD_CPU_LIBRARY osdCPU REQUIRED)
if(NOT TARGET OpenSubdiv::osdCPU)
  add_library(OpenSubdiv::osdCPU UNKNOWN IMPORTED)
  set_target_properties(OpenSubdiv::osdCPU PROPERTIES IMPORTED_LOCATION "${OSD_CPU_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${OSD_INCLUDE_DIR}")
endif()
