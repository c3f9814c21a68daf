# hullcap_add_test(<name> SOURCES <files...> LIBS <targets...> [LABELS <labels...>])
# One gtest executable per area; ctest sees each TEST() via gtest_discover_tests.
function(hullcap_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock hullcap_warnings)
  target_compile_definitions(${name} PRIVATE
    HULLCAP_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    HULLCAP_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  # Targets listed in tests/sanitize.txt also run under ASan+UBSan, those in
  # tests/tsan.txt under ThreadSanitizer (tools/test.sh runs their executables).
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}")
endfunction()

file(GLOB _areas LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _areas)
foreach(_a IN LISTS _areas)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${_a} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_a}/CMakeLists.txt)
    add_subdirectory(${_a})
  endif()
endforeach()
