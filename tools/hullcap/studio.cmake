target_link_libraries(hullcap PRIVATE hullcap_studio hullcap_take hullcap_motion TBB::tbb opencv_imgcodecs)
