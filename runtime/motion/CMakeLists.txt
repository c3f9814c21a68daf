# BVH reader, skeleton mapping to the 15 joints, motion clips for the studio.
add_library(hullcap_motion
  bvh.cpp
  skeleton.cpp
  motion.cpp
)
target_include_directories(hullcap_motion PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_motion PUBLIC hullcap_core Eigen3::Eigen nlohmann_json::nlohmann_json
                      fmt::fmt PRIVATE hullcap_warnings)
