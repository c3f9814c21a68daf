# The message vocabulary (frame set) and the typed pipeline builder over the
# oneTBB flow graph.
add_library(hullcap_flow pipeline.cpp frame_set.cpp)
target_include_directories(hullcap_flow PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_flow PUBLIC hullcap_core hullcap_ring hullcap_pool hullcap_trace
                      TBB::tbb opencv_core PRIVATE hullcap_warnings)
if(HULLCAP_SANITIZE STREQUAL "address")
  # oneTBB's graph_task::destruct_and_deallocate static_casts `this` to the
  # derived task after running its destructor, which UBSan's vptr check
  # reports from every flow-graph instantiation; the rest of UBSan stays on.
  target_compile_options(hullcap_flow PUBLIC -fno-sanitize=vptr)
endif()
