# hullcap-train-skin: trains the shipped skin table (data/skin/) from labelled pixels.
add_executable(hullcap-train-skin main.cpp)
target_link_libraries(hullcap-train-skin PRIVATE hullcap_segmentation CLI11::CLI11 fmt::fmt
                      opencv_imgcodecs hullcap_warnings)
target_compile_definitions(hullcap-train-skin PRIVATE
  HULLCAP_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
set_target_properties(hullcap-train-skin PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
