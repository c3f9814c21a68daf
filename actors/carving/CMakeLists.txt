# hullcap_carving: visual hull on a voxel grid. Backends: gold (per-voxel
# reference), cpu (coarse-to-fine, bit-identical to gold), egl (in egl/, by
# its own target when built with HULLCAP_WITH_EGL).
add_library(hullcap_carving
  carver.cpp
  gold_carver.cpp
  cpu_carver.cpp
  cpu_carver_portable.cpp
  mask_tiles.cpp
  edge_distance.cpp
  synthetic.cpp
  middlebury.cpp
)
# The CPU carver's kernel again with AVX2 + FMA, chosen at run time.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_sources(hullcap_carving PRIVATE cpu_carver_avx2.cpp)
  set_source_files_properties(cpu_carver_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  target_compile_definitions(hullcap_carving PRIVATE HULLCAP_CARVE_HAVE_AVX2=1)
endif()
target_include_directories(hullcap_carving PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_carving PUBLIC hullcap_core hullcap_geometry opencv_core opencv_imgproc
                      opencv_imgcodecs TBB::tbb PRIVATE hullcap_warnings)
if(HULLCAP_WITH_EGL AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/egl/CMakeLists.txt)
  add_subdirectory(egl)
  target_link_libraries(hullcap_carving PUBLIC hullcap_carving_egl)
endif()
