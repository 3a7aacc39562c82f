add_executable(hairlod main.cpp common.cpp frame_stats.cpp simulate.cpp info.cpp run.cpp render.cpp
  render_output.cpp)
target_link_libraries(hairlod PRIVATE hairlod_render hairlod_sim hairlod_style hairlod_io
  hairlod_options CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json TBB::tbb)
set_target_properties(hairlod PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
