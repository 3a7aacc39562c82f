add_library(hairlod_core core.cpp)
target_include_directories(hairlod_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(hairlod_core PUBLIC Eigen3::Eigen PRIVATE hairlod_options)
