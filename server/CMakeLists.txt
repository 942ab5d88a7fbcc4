# chaindyn-server: flags/env, worker pool, listen, signals. All behaviour lives in chaindyn_api.
add_executable(chaindyn-server main.cpp)
target_link_libraries(chaindyn-server PRIVATE chaindyn::api)
install(TARGETS chaindyn-server RUNTIME DESTINATION bin)
# The renderer processes it starts (--render-processes) run chaindyn-renderer.
add_dependencies(chaindyn-server chaindyn-renderer)
install(TARGETS chaindyn-renderer RUNTIME DESTINATION bin)
