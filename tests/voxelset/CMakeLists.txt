hullcap_add_test(test_voxelset SOURCES voxel_set_test.cpp components_test.cpp
                 LIBS hullcap_voxelset LABELS runtime)
