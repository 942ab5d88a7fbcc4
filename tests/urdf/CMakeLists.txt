# urdf_tests: the URDF loader (core/urdf) and the bundled robots (robots/).
file(GLOB URDF_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(urdf_tests ${URDF_TEST_SOURCES})
target_link_libraries(urdf_tests PRIVATE chaindyn::urdf chaindyn::core GTest::gtest_main)
target_include_directories(urdf_tests PRIVATE ${PROJECT_SOURCE_DIR})
# localedef (glibc's libc-bin) builds the de_DE locale of locale_test.cpp when none is installed;
# without it that test skips.
find_program(CHAINDYN_LOCALEDEF localedef)
if(NOT CHAINDYN_LOCALEDEF)
  set(CHAINDYN_LOCALEDEF "")
endif()
target_compile_definitions(urdf_tests PRIVATE CHAINDYN_ROBOTS_DIR="${PROJECT_SOURCE_DIR}/robots"
                                              CHAINDYN_LOCALEDEF="${CHAINDYN_LOCALEDEF}")
gtest_discover_tests(urdf_tests DISCOVERY_TIMEOUT 60)

# The committed meshes are what tools/chaindyn_meshgen writes, byte for byte.
if(TARGET chaindyn_meshgen)
  add_test(NAME meshgen_reproduces_robots COMMAND chaindyn_meshgen --check ${PROJECT_SOURCE_DIR}/robots)
endif()
