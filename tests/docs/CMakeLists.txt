# docs_tests: the repository's documents checked against the tree (no library under test).
file(GLOB DOCS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(docs_tests ${DOCS_TEST_SOURCES})
target_link_libraries(docs_tests PRIVATE GTest::gtest_main)
target_compile_definitions(docs_tests PRIVATE CHAINDYN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(docs_tests DISCOVERY_TIMEOUT 120)
