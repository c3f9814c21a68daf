# Segmentation actor: background model, silhouette clean-up, skin LUT, per-camera segmenter.
add_library(hullcap_segmentation
  background_model.cpp
  baseline.cpp
  cleanup.cpp
  skin_lut.cpp
  skin_training.cpp
  segmenter.cpp
  synthetic.cpp
)
target_include_directories(hullcap_segmentation PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_segmentation PUBLIC hullcap_core hullcap_geometry opencv_core opencv_imgproc TBB::tbb
                      PRIVATE hullcap_warnings)
