# render_tests: the renderer's GoogleTest suite (one file per render/ source, plus goldens).
file(GLOB RENDER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(render_tests ${RENDER_TEST_SOURCES})
target_link_libraries(render_tests PRIVATE chaindyn::render GTest::gtest_main)
add_dependencies(render_tests chaindyn-renderer)  # render_process_test draws through it
if(TARGET chaindyn::urdf)
  target_link_libraries(render_tests PRIVATE chaindyn::urdf)
  target_compile_definitions(render_tests PRIVATE CHAINDYN_HAVE_URDF=1)
endif()
# goldens live in the source tree; CHAINDYN_REGEN_GOLDENS=1 rewrites them (scripts/regen-goldens.sh)
target_compile_definitions(render_tests PRIVATE CHAINDYN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(render_tests DISCOVERY_TIMEOUT 120)
