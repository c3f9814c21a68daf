# bench_egl: the EGL carver's methods (blend, single-pass, compute) beside the
# CPU carver and gold on the same synthetic masks (Google Benchmark).
if(NOT HULLCAP_BUILD_BENCHMARKS OR NOT TARGET hullcap_carving_egl)
  return()
endif()
find_package(benchmark REQUIRED)
add_executable(bench_egl bench_egl.cpp)
target_link_libraries(bench_egl PRIVATE hullcap_carving hullcap_carving_egl benchmark::benchmark
                      hullcap_warnings)
if(TARGET hullcap_visibility_egl)
  target_link_libraries(bench_egl PRIVATE hullcap_visibility hullcap_visibility_egl)
  target_compile_definitions(bench_egl PRIVATE HULLCAP_BENCH_VISIBILITY=1)
endif()
set_target_properties(bench_egl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
