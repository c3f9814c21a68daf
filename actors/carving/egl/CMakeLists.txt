# hullcap_carving_egl: the GPU carver (paper section 2.2) on headless EGL.
# Added by actors/carving/CMakeLists.txt when HULLCAP_WITH_EGL is ON.
if(NOT TARGET hullcap_gl)
  message(STATUS "hullcap: no EGL (hullcap_gl); the egl carving backend is not built")
  return()
endif()
add_library(hullcap_carving_egl
  egl_carver.cpp
)
target_include_directories(hullcap_carving_egl PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(hullcap_carving_egl PUBLIC HULLCAP_HAVE_EGL=1)
# hullcap_carving links this target back (its factory calls create_egl_carver);
# CMake repeats the two static libraries on the link line.
target_link_libraries(hullcap_carving_egl PUBLIC hullcap_core hullcap_geometry hullcap_gl opencv_core
                      PRIVATE hullcap_carving spdlog::spdlog hullcap_warnings)
