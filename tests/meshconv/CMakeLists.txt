# meshconv_tests: the triangle format, the importer (in process) and the confined converter
# through its client (the real chaindyn-meshconv executable).
find_package(assimp REQUIRED)  # import_test reads a file as assimp did before the converter's own steps
add_executable(meshconv_tests format_test.cpp import_test.cpp client_test.cpp)
target_link_libraries(meshconv_tests PRIVATE chaindyn::meshformat chaindyn::meshimport assimp::assimp GTest::gtest_main)
add_dependencies(meshconv_tests chaindyn-meshconv)
target_compile_definitions(meshconv_tests PRIVATE CHAINDYN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(meshconv_tests DISCOVERY_TIMEOUT 60)
