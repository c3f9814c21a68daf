# hullcap_carving: visual hull on a voxel grid. Backends: gold (per-voxel
# reference), cpu (coarse-to-fine, bit-identical to gold), egl (in egl/, by
# its own target when built with HULLCAP_WITH_EGL).
add_library(hullcap_carving
  carver.cpp
  gold_carver.cpp
  cpu_carver.cpp
  mask_tiles.cpp
  edge_distance.cpp
  synthetic.cpp
  middlebury.cpp
)
target_include_directories(hullcap_carving PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_carving PUBLIC hullcap_core hullcap_geometry opencv_core opencv_imgproc
                      opencv_imgcodecs TBB::tbb PRIVATE hullcap_warnings)
if(HULLCAP_WITH_EGL AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/egl/CMakeLists.txt)
  add_subdirectory(egl)
  target_link_libraries(hullcap_carving PUBLIC hullcap_carving_egl)
endif()
