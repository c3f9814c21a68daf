hullcap_add_test(test_ring SOURCES ring_test.cpp LIBS hullcap_ring Threads::Threads LABELS runtime)
hullcap_add_test(test_pool SOURCES pool_test.cpp LIBS hullcap_pool hullcap_flow Threads::Threads
                 LABELS runtime)
hullcap_add_test(test_flow SOURCES flow_test.cpp trace_test.cpp
                 LIBS hullcap_flow hullcap_trace nlohmann_json::nlohmann_json Threads::Threads
                 LABELS runtime)
hullcap_add_test(test_stress SOURCES stress_test.cpp
                 LIBS hullcap_pipeline_stress nlohmann_json::nlohmann_json LABELS runtime)
