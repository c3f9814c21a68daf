hullcap_add_test(test_segmentation
  SOURCES background_test.cpp cleanup_test.cpp segmenter_test.cpp skin_test.cpp
  LIBS hullcap_segmentation hullcap_geometry opencv_core opencv_imgproc
  LABELS actors)
