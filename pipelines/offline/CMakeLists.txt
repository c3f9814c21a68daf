add_library(hullcap_pipeline_offline offline.cpp)
target_include_directories(hullcap_pipeline_offline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_pipeline_offline
  PUBLIC hullcap_pipeline_capture hullcap_take hullcap_studio hullcap_poses hullcap_trace
  PRIVATE hullcap_warnings spdlog::spdlog nlohmann_json::nlohmann_json TBB::tbb)
