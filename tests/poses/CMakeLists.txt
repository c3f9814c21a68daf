hullcap_add_test(test_poses SOURCES poses_io_test.cpp evaluation_test.cpp LIBS hullcap_poses LABELS runtime)
