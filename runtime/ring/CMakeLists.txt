# Bounded lock-free single-producer / single-consumer ring (header only).
add_library(hullcap_ring INTERFACE)
target_include_directories(hullcap_ring INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap_ring INTERFACE hullcap_core)
