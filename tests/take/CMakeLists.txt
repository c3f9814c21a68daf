hullcap_add_test(test_take SOURCES take_test.cpp LIBS hullcap_take opencv_imgcodecs LABELS runtime)
