# One test executable per part; each part's tests live in tests/<part>/ and mirror its sources.
foreach(part core urdf meshconv render api server deploy browser)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
