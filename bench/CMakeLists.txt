add_executable(bench_dynamics bench_dynamics.cpp)
target_link_libraries(bench_dynamics PRIVATE hairlod_sim hairlod_style hairlod_io hairlod_options
  benchmark::benchmark TBB::tbb)
target_compile_definitions(bench_dynamics PRIVATE HAIRLOD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(bench_dynamics PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(bench_lod bench_lod.cpp)
target_link_libraries(bench_lod PRIVATE hairlod_sim hairlod_lod hairlod_style hairlod_options
  benchmark::benchmark TBB::tbb)
set_target_properties(bench_lod PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(bench_collide bench_collide.cpp)
target_link_libraries(bench_collide PRIVATE hairlod_sim hairlod_collide hairlod_style hairlod_options
  benchmark::benchmark TBB::tbb)
set_target_properties(bench_collide PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(bench_mesh_bvh bench_mesh_bvh.cpp)
target_link_libraries(bench_mesh_bvh PRIVATE hairlod_collide hairlod_style hairlod_options
  benchmark::benchmark)
set_target_properties(bench_mesh_bvh PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE hairlod_render hairlod_sim hairlod_lod hairlod_style hairlod_io
  hairlod_options benchmark::benchmark TBB::tbb)
set_target_properties(bench_render PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
