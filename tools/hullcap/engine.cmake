# The runtime engine's sub-commands (stress).
target_link_libraries(hullcap PRIVATE hullcap_pipeline_stress hullcap_flow hullcap_trace
                      nlohmann_json::nlohmann_json)
