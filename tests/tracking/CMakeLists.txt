hullcap_add_test(test_tracking SOURCES tracker_test.cpp one_euro_test.cpp body_json_test.cpp
                 LIBS hullcap_tracking LABELS actors)
