file(GLOB HAIRLOD_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM HAIRLOD_SIM_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/dynamics_kernel.cpp)

# The dynamics kernel, once per instruction set; dynamics.cpp picks one at run time.
foreach(isa avx2 avx512)
  add_library(hairlod_sim_kernel_${isa} OBJECT dynamics_kernel.cpp)
  target_link_libraries(hairlod_sim_kernel_${isa} PRIVATE hairlod_core hairlod_options)
  if(isa STREQUAL "avx2")
    target_compile_definitions(hairlod_sim_kernel_${isa} PRIVATE HAIRLOD_KERNEL_NS=kernel_avx2 HAIRLOD_SIMD_WIDTH=8)
    target_compile_options(hairlod_sim_kernel_${isa} PRIVATE -march=x86-64-v3)
  else()
    target_compile_definitions(hairlod_sim_kernel_${isa} PRIVATE HAIRLOD_KERNEL_NS=kernel_avx512 HAIRLOD_SIMD_WIDTH=16)
    target_compile_options(hairlod_sim_kernel_${isa} PRIVATE -march=x86-64-v4 -mprefer-vector-width=512)
  endif()
endforeach()

add_library(hairlod_sim ${HAIRLOD_SIM_SOURCES}
  $<TARGET_OBJECTS:hairlod_sim_kernel_avx2> $<TARGET_OBJECTS:hairlod_sim_kernel_avx512>)
target_link_libraries(hairlod_sim PUBLIC hairlod_core hairlod_lod hairlod_collide PRIVATE hairlod_options TBB::tbb)
