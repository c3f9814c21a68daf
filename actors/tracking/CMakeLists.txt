add_library(hullcap_tracking
  tracker.cpp
  tracker_options.cpp
  body_json.cpp
  one_euro.cpp
  synthetic_body.cpp
)
target_include_directories(hullcap_tracking PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_tracking PUBLIC hullcap_voxelset hullcap_poses hullcap_geometry hullcap_core
                      Eigen3::Eigen PRIVATE hullcap_warnings)
