hullcap_add_test(test_studio SOURCES body_test.cpp rig_test.cpp renderer_test.cpp
                 LIBS hullcap_studio LABELS actors)
