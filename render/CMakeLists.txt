# chaindyn_render: scene from (robot, q) -> OSMesa pixels -> PNG (docs/render.md).
# Links the core and the URDF Robot interface (core/urdf/robot.hpp: header only for this part),
# OSMesa (llvmpipe, the CPU rasteriser), libpng, and meshconv's format + client: meshes are
# converted by the chaindyn-meshconv process (assimp runs only there).
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(PNG REQUIRED)
find_package(Threads REQUIRED)

add_library(chaindyn_render
  scene.cpp
  mesh_cache.cpp
  camera.cpp
  renderer.cpp
  png.cpp
  frames.cpp
  viewer_page.cpp
  caption.cpp
  worker_wire.cpp
  render_process.cpp
)
add_library(chaindyn::render ALIAS chaindyn_render)
target_include_directories(chaindyn_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(chaindyn_render
  PUBLIC chaindyn::core chaindyn::meshformat Threads::Threads
  PRIVATE PkgConfig::OSMESA PNG::PNG)
# OSMesa exports the GL entry points itself (docs/render.md): prototypes, no loader.
target_compile_definitions(chaindyn_render PRIVATE GL_GLEXT_PROTOTYPES)
set_target_properties(chaindyn_render PROPERTIES POSITION_INDEPENDENT_CODE ON)

# chaindyn-renderer: draws pictures for a parent process in its own OSMesa screen
# (render/render_process.hpp). Found beside the running executable, else at this build path;
# a plain path, not $<TARGET_FILE>, since the executable itself links chaindyn_render.
add_executable(chaindyn-renderer worker_main.cpp)
target_link_libraries(chaindyn-renderer PRIVATE chaindyn_render)
target_compile_definitions(chaindyn_render PRIVATE
  CHAINDYN_RENDERER_BUILD_PATH="${CMAKE_CURRENT_BINARY_DIR}/chaindyn-renderer")
