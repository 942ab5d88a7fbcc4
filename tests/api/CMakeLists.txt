# api_tests: unit tests of the codecs and readers, and integration tests that start the real
# server in-process on a free port (bind_to_any_port) and talk to it with httplib::Client.
file(GLOB API_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(api_tests ${API_TEST_SOURCES})
# libarchive writes the package archives the upload tests send (archive_test.cpp).
pkg_check_modules(LIBARCHIVE REQUIRED IMPORTED_TARGET libarchive)
# expat (libexpat1-dev) parses the plots plot_svg_test.cpp checks for well-formed XML.
find_package(EXPAT REQUIRED)
target_link_libraries(api_tests PRIVATE chaindyn::api GTest::gtest_main PkgConfig::LIBARCHIVE EXPAT::EXPAT)
add_dependencies(api_tests chaindyn-renderer)
target_compile_definitions(api_tests PRIVATE CHAINDYN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(api_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
