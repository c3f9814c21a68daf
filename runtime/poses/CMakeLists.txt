add_library(hullcap_poses poses_io.cpp evaluation.cpp)
target_include_directories(hullcap_poses PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_poses PUBLIC hullcap_core nlohmann_json::nlohmann_json PRIVATE hullcap_warnings)
