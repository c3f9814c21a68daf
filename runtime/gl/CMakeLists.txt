# hullcap_gl: headless EGL display/context and RAII GL objects. Only EGL is
# linked; GL entry points are loaded through eglGetProcAddress so the same
# binary drives desktop GL or GLES on Mesa or NVIDIA.
if(NOT HULLCAP_WITH_EGL)
  return()
endif()
find_package(OpenGL COMPONENTS EGL)
if(NOT OpenGL_EGL_FOUND)
  message(WARNING "hullcap: EGL not found (install libegl-dev); building without the EGL backends")
  return()
endif()

add_library(hullcap_gl
  egl_context.cpp
  gl_functions.cpp
  gl_objects.cpp
)
target_include_directories(hullcap_gl PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_gl PUBLIC hullcap_core OpenGL::EGL PRIVATE spdlog::spdlog hullcap_warnings)
