# Per-frame trace records, latency summary and the Chrome trace-event writer.
add_library(hullcap_trace trace.cpp)
target_include_directories(hullcap_trace PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_trace PUBLIC hullcap_core nlohmann_json::nlohmann_json
                      PRIVATE fmt::fmt hullcap_warnings)
