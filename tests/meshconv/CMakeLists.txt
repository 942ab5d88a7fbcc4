# meshconv_tests: the triangle format, the importer (in process) and the confined converter
# through its client (the real chaindyn-meshconv executable).
add_executable(meshconv_tests format_test.cpp import_test.cpp client_test.cpp)
target_link_libraries(meshconv_tests PRIVATE chaindyn::meshformat chaindyn::meshimport GTest::gtest_main)
add_dependencies(meshconv_tests chaindyn-meshconv)
target_compile_definitions(meshconv_tests PRIVATE CHAINDYN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(meshconv_tests DISCOVERY_TIMEOUT 60)
