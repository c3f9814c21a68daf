hullcap_add_test(test_carving SOURCES carve_backend_test.cpp carving_test.cpp middlebury_test.cpp
                 LIBS hullcap_carving LABELS carving)
