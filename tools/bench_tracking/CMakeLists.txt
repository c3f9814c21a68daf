if(HULLCAP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(bench_tracking bench_tracking.cpp)
  target_include_directories(bench_tracking PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(bench_tracking PRIVATE hullcap_tracking benchmark::benchmark hullcap_warnings)
endif()

