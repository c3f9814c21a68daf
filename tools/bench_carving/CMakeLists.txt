# Google Benchmark: gold vs cpu carving side by side (and Open3D's
# VoxelGrid::CarveSilhouette with HULLCAP_WITH_OPEN3D), visibility + skin.
if(HULLCAP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(bench_carving bench_carving.cpp)
  target_include_directories(bench_carving PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(bench_carving PRIVATE hullcap_carving hullcap_visibility
                        benchmark::benchmark hullcap_warnings)
  if(HULLCAP_WITH_OPEN3D)
    find_package(Open3D REQUIRED)
    target_sources(bench_carving PRIVATE open3d_peer.cpp)
    target_link_libraries(bench_carving PRIVATE Open3D::Open3D)
    target_compile_definitions(bench_carving PRIVATE HULLCAP_BENCH_OPEN3D=1)
  endif()
  set_target_properties(bench_carving PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
endif()
