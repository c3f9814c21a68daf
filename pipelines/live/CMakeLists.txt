add_library(hullcap_pipeline_live live.cpp)
target_include_directories(hullcap_pipeline_live PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_pipeline_live
  PUBLIC hullcap_pipeline_capture hullcap_studio hullcap_pool hullcap_poses hullcap_trace
  PRIVATE hullcap_warnings spdlog::spdlog nlohmann_json::nlohmann_json)
