# `hullcap stress`: the real runtime with synthetic cameras and busy-work stages.
add_library(hullcap_pipeline_stress stress.cpp)
target_include_directories(hullcap_pipeline_stress PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_pipeline_stress PUBLIC hullcap_flow hullcap_pool hullcap_trace
                      PRIVATE hullcap_warnings TBB::tbb)
