add_library(hullcap_geometry
  camera.cpp
  voxel_grid.cpp
)
target_include_directories(hullcap_geometry PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_geometry PUBLIC hullcap_core Eigen3::Eigen opencv_core opencv_calib3d
                      PRIVATE hullcap_warnings)
