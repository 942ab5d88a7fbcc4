# contact_tests: the narrow phase and shapes (contact/) and the contact step of Simulate
# (core/contact.hpp) against closed-form physics.
file(GLOB CONTACT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(contact_tests ${CONTACT_TEST_SOURCES})
target_link_libraries(contact_tests PRIVATE chaindyn::contact chaindyn::urdf chaindyn::core GTest::gtest_main)
target_include_directories(contact_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(contact_tests PRIVATE CHAINDYN_ROBOTS_DIR="${PROJECT_SOURCE_DIR}/robots")
gtest_discover_tests(contact_tests DISCOVERY_TIMEOUT 60)
