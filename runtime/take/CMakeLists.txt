add_library(hullcap_take take.cpp)
target_include_directories(hullcap_take PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_take PUBLIC hullcap_core hullcap_geometry hullcap_poses
                      nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs
                      PRIVATE spdlog::spdlog hullcap_warnings)
