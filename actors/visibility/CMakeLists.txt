# hullcap_visibility: surface voxels, item-buffer visibility per camera (CPU;
# EGL in egl/ when built with HULLCAP_WITH_EGL), skin voxels, the tracker's sets.
add_library(hullcap_visibility
  visibility.cpp
  cpu_visibility.cpp
)
target_include_directories(hullcap_visibility PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_visibility PUBLIC hullcap_core hullcap_geometry opencv_core TBB::tbb
                      PRIVATE hullcap_warnings)
if(HULLCAP_WITH_EGL AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/egl/CMakeLists.txt)
  add_subdirectory(egl)
  target_link_libraries(hullcap_visibility PUBLIC hullcap_visibility_egl)
endif()
