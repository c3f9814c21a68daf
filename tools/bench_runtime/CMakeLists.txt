# Runtime benchmarks: the SPSC ring against tbb::concurrent_bounded_queue,
# and the pipeline's own overhead per frame set with zero-cost stages.
if(HULLCAP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(bench_runtime bench_ring.cpp bench_pipeline.cpp)
  target_include_directories(bench_runtime PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(bench_runtime PRIVATE hullcap_ring hullcap_flow hullcap_pipeline_stress
                        TBB::tbb benchmark::benchmark benchmark::benchmark_main Threads::Threads
                        hullcap_warnings)
endif()
