add_library(hullcap_voxelset
  voxel_set.cpp
  components.cpp
)
target_include_directories(hullcap_voxelset PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_voxelset PUBLIC hullcap_geometry hullcap_core Eigen3::Eigen
                      PRIVATE hullcap_warnings)
