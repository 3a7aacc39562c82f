# One GoogleTest program per layer; one test file per source file (tests/<layer>/test_<file>.cpp).
function(hairlod_layer_tests layer)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(test_${layer} ${sources})
  target_link_libraries(test_${layer} PRIVATE ${ARGN} hairlod_options GTest::gtest_main)
  target_include_directories(test_${layer} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(test_${layer} PRIVATE
    HAIRLOD_SOURCE_DIR="${PROJECT_SOURCE_DIR}" HAIRLOD_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  gtest_discover_tests(test_${layer} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${layer})
endfunction()

hairlod_layer_tests(core hairlod_core)
hairlod_layer_tests(io hairlod_io)
hairlod_layer_tests(style hairlod_style)
# (hairlod_io: the collision tests run the shipped scenes, scenes/*.json)
hairlod_layer_tests(sim hairlod_sim hairlod_style hairlod_io TBB::tbb)
# test_surface checks the tables against OpenSubdiv's own PrimvarRefiner
hairlod_layer_tests(geom hairlod_geom OpenSubdiv::osdCPU)
hairlod_layer_tests(collide hairlod_collide hairlod_style fcl)
# (hairlod_io: the level-of-detail tests run the shipped camera paths, scenes/*.json)
hairlod_layer_tests(lod hairlod_lod hairlod_sim hairlod_style hairlod_io TBB::tbb)
if(TARGET hairlod)
  add_test(NAME cli COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.py $<TARGET_FILE:hairlod> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli PROPERTIES LABELS cli TIMEOUT 300)
endif()
if(TARGET hairlod_render)
  # renders need a working EGL; without one the tests skip (GTEST_SKIP), on these machines
  # they run on llvmpipe
  hairlod_layer_tests(render hairlod_render hairlod_sim hairlod_style hairlod_io TBB::tbb
    PkgConfig::EPOXY)
  if(TARGET test_render)
    set_tests_properties(${test_render_TESTS} PROPERTIES ENVIRONMENT "GALLIUM_DRIVER=llvmpipe")
  endif()
endif()
