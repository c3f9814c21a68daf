# Every module folder with a CMakeLists.txt is one library target.
file(GLOB _modules LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _modules)
foreach(_m IN LISTS _modules)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${_m} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_m}/CMakeLists.txt)
    add_subdirectory(${_m})
  endif()
endforeach()
