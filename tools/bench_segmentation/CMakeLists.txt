# Google Benchmark of segmentation: ours (4 cameras, parallel) beside the plain
# OpenCV absdiff + threshold + connectedComponents baseline, and each stage.
if(HULLCAP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(bench_segmentation bench_segmentation.cpp)
  target_link_libraries(bench_segmentation PRIVATE hullcap_segmentation benchmark::benchmark
                        hullcap_warnings)
  set_target_properties(bench_segmentation PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
endif()
