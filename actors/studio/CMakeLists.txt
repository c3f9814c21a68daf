add_library(hullcap_studio body.cpp rig.cpp renderer.cpp studio_source.cpp)
target_include_directories(hullcap_studio PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_studio PUBLIC hullcap_core hullcap_geometry hullcap_poses hullcap_motion TBB::tbb
                      opencv_core opencv_imgproc opencv_imgcodecs PRIVATE hullcap_warnings)
