# The message vocabulary (frame set) and the typed pipeline builder over the
# oneTBB flow graph.
add_library(hullcap_flow pipeline.cpp frame_set.cpp)
target_include_directories(hullcap_flow PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_flow PUBLIC hullcap_core hullcap_ring hullcap_pool hullcap_trace
                      TBB::tbb opencv_core PRIVATE hullcap_warnings)
