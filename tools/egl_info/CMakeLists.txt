# hullcap-egl-info: which EGL platform, GPU and GL version hullcap would use.
if(NOT TARGET hullcap_gl)
  return()
endif()
add_executable(hullcap-egl-info egl_info.cpp)
target_link_libraries(hullcap-egl-info PRIVATE hullcap_gl CLI11::CLI11 fmt::fmt hullcap_warnings)
set_target_properties(hullcap-egl-info PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
