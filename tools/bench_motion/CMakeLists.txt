# Parse + forward-kinematics speed of the BVH reader on whole clips.
if(HULLCAP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(bench_motion bench_motion.cpp)
  target_link_libraries(bench_motion PRIVATE hullcap_motion benchmark::benchmark hullcap_warnings)
  target_compile_definitions(bench_motion PRIVATE
    HULLCAP_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
endif()
