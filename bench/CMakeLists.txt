add_executable(bench_dynamics bench_dynamics.cpp)
target_link_libraries(bench_dynamics PRIVATE hairlod_sim hairlod_style hairlod_options
  benchmark::benchmark TBB::tbb)
set_target_properties(bench_dynamics PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
