if(HULLCAP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(bench_tracking bench_tracking.cpp)
  target_include_directories(bench_tracking PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(bench_tracking PRIVATE hullcap_tracking benchmark::benchmark hullcap_warnings)
endif()

# Tracker accuracy on a studio take carved from its true masks (a tuning aid
# that does not need the segmentation stage): hullcap-track-take.
if(TARGET hullcap_carving AND TARGET hullcap_visibility AND TARGET hullcap_take)
  add_executable(hullcap-track-take track_take.cpp)
  target_include_directories(hullcap-track-take PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(hullcap-track-take PRIVATE hullcap_tracking hullcap_carving hullcap_visibility
                        hullcap_take hullcap_poses CLI11::CLI11 fmt::fmt hullcap_warnings)
endif()
