# Google Benchmark of the studio: rendering 4 x 640x480 frame sets, and JPEG
# encoding with OpenCV against libturbojpeg on the same rendered frames.
if(HULLCAP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  pkg_check_modules(TURBOJPEG IMPORTED_TARGET libturbojpeg)
  add_executable(hullcap-bench-studio bench_studio.cpp)
  target_include_directories(hullcap-bench-studio PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(hullcap-bench-studio PRIVATE hullcap_studio opencv_imgcodecs TBB::tbb
                        benchmark::benchmark hullcap_warnings)
  if(TURBOJPEG_FOUND)
    target_link_libraries(hullcap-bench-studio PRIVATE PkgConfig::TURBOJPEG)
    target_compile_definitions(hullcap-bench-studio PRIVATE HULLCAP_HAVE_TURBOJPEG=1)
  endif()
endif()
