# Fixed pools of equal-size blocks handed out as reference-counted buffers.
add_library(hullcap_pool buffer_pool.cpp)
target_include_directories(hullcap_pool PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_pool PUBLIC hullcap_core opencv_core PRIVATE hullcap_warnings)
