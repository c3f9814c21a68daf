hullcap_add_test(test_motion SOURCES bvh_test.cpp motion_test.cpp
                 LIBS hullcap_motion LABELS runtime)
