# The capture chain shared by the offline and live pipelines:
# segmentation -> carving -> visibility + skin -> tracking, wired on runtime/flow.
add_library(hullcap_pipeline_capture capture.cpp)
target_include_directories(hullcap_pipeline_capture PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_pipeline_capture
  PUBLIC hullcap_flow hullcap_segmentation hullcap_carving hullcap_visibility hullcap_tracking
         hullcap_poses TBB::tbb
  PRIVATE hullcap_warnings spdlog::spdlog)
