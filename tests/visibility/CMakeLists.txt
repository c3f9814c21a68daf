hullcap_add_test(test_visibility SOURCES visibility_test.cpp
                 LIBS hullcap_visibility hullcap_carving LABELS visibility)
