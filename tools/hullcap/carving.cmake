# Libraries of the carving and visibility sub-commands (bench carve).
target_link_libraries(hullcap PRIVATE hullcap_carving hullcap_visibility)
