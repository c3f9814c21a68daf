# The `hullcap` program: one cmd_<name>.cpp per sub-command, each registering
# itself with the command registry (tools/hullcap/command.hpp).
file(GLOB HULLCAP_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hullcap/cmd_*.cpp)
add_executable(hullcap hullcap/main.cpp hullcap/command.cpp ${HULLCAP_CMD_SOURCES})
target_include_directories(hullcap PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hullcap PRIVATE hullcap_core CLI11::CLI11 spdlog::spdlog fmt::fmt hullcap_warnings)
# Sub-commands add the pipeline / actor libraries they use here:
set_property(GLOBAL PROPERTY HULLCAP_TOOL_LIBS "")
file(GLOB _tool_cmake CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hullcap/*.cmake)
list(SORT _tool_cmake)
foreach(_f IN LISTS _tool_cmake)
  include(${_f})
endforeach()
set_target_properties(hullcap PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# Other tools (skin table trainer, benchmarks) live in their own folders.
file(GLOB _tool_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _tool_dirs)
foreach(_d IN LISTS _tool_dirs)
  if(NOT _d STREQUAL "hullcap" AND IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${_d}
     AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_d}/CMakeLists.txt)
    add_subdirectory(${_d})
  endif()
endforeach()
