# hullcap_visibility_egl: the item buffer rendered on the GPU through headless
# EGL. Added by actors/visibility/CMakeLists.txt when HULLCAP_WITH_EGL is ON.
if(NOT TARGET hullcap_gl)
  message(STATUS "hullcap: no EGL (hullcap_gl); the egl visibility backend is not built")
  return()
endif()
add_library(hullcap_visibility_egl
  egl_visibility.cpp
)
target_include_directories(hullcap_visibility_egl PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(hullcap_visibility_egl PUBLIC HULLCAP_HAVE_EGL=1)
# hullcap_visibility links this target back (its factory calls
# create_egl_visibility); CMake repeats the two static libraries when linking.
target_link_libraries(hullcap_visibility_egl PUBLIC hullcap_core hullcap_geometry hullcap_gl opencv_core
                      PRIVATE hullcap_visibility spdlog::spdlog hullcap_warnings)
