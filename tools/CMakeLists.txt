# tools/: programs that produce the project's data.
#
# chaindyn_meshgen writes the bundled robots' meshes (robots/<name>/meshes/*.stl|obj|dae) from
# simple solids (housings, tubes, flanges). The meshes are committed as data; the test
# `meshgen_reproduces_robots` (tests/urdf) runs `chaindyn_meshgen --check robots/` and fails if
# a committed mesh differs from what the generator writes.
add_executable(chaindyn_meshgen meshgen/main.cpp meshgen/mesh.cpp meshgen/robots.cpp)
target_include_directories(chaindyn_meshgen PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chaindyn_meshgen PRIVATE Eigen3::Eigen)
# Byte-identical output on every machine: no FMA contraction (x86-64-v2 vs -march=native).
target_compile_options(chaindyn_meshgen PRIVATE -ffp-contract=off)
