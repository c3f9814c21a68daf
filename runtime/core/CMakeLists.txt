add_library(hullcap_core
  error.cpp
  joints.cpp
)
target_include_directories(hullcap_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_core PUBLIC Eigen3::Eigen fmt::fmt PRIVATE hullcap_warnings)
target_compile_definitions(hullcap_core PUBLIC HULLCAP_DATA_DIR="${HULLCAP_DATA_DIR}")
