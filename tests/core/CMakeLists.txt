file(GLOB CORE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(core_tests ${CORE_TEST_SOURCES})
target_link_libraries(core_tests PRIVATE chaindyn::core GTest::gtest_main)
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60)

# A separate executable: it replaces malloc to count the heap allocations of the algorithms.
add_executable(core_alloc_tests ${CMAKE_CURRENT_SOURCE_DIR}/alloc/no_allocation_test.cpp)
target_link_libraries(core_alloc_tests PRIVATE chaindyn::core GTest::gtest_main)
gtest_discover_tests(core_alloc_tests DISCOVERY_TIMEOUT 60)
