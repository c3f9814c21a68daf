hullcap_add_test(test_geometry SOURCES camera_test.cpp voxel_grid_test.cpp
                 LIBS hullcap_geometry opencv_core LABELS runtime)
