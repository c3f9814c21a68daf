hullcap_add_test(test_studio SOURCES body_test.cpp rig_test.cpp renderer_test.cpp studio_take_test.cpp
                 LIBS hullcap_studio hullcap_take hullcap_motion LABELS actors)
