# Libraries of the segmentation sub-commands (bench segment).
target_link_libraries(hullcap PRIVATE hullcap_segmentation hullcap_take)
