# meshconv: the out-of-process mesh converter (docs/render.md, "Meshes").
#   chaindyn_meshformat  the triangle format (reader/writer) and the client that runs the
#                        converter (ConvertMesh); no assimp: the server links this
#   chaindyn_meshimport  assimp -> TriMesh; only the converter and the fuzzers link it
#   chaindyn-meshconv    the confined converter executable (seccomp, rlimits)
find_package(assimp REQUIRED)
pkg_check_modules(SECCOMP REQUIRED IMPORTED_TARGET libseccomp)

add_library(chaindyn_meshimport import.cpp format.cpp)
add_library(chaindyn::meshimport ALIAS chaindyn_meshimport)
target_include_directories(chaindyn_meshimport PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(chaindyn_meshimport PRIVATE assimp::assimp)

add_executable(chaindyn-meshconv main.cpp confine.cpp)
target_link_libraries(chaindyn-meshconv PRIVATE chaindyn::meshimport PkgConfig::SECCOMP)

add_library(chaindyn_meshformat format.cpp client.cpp)
add_library(chaindyn::meshformat ALIAS chaindyn_meshformat)
target_include_directories(chaindyn_meshformat PUBLIC ${PROJECT_SOURCE_DIR})
set_target_properties(chaindyn_meshformat PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The build tree's converter: found last, after the setting, $CHAINDYN_MESHCONV and the folder
# of the running executable (client.hpp).
target_compile_definitions(chaindyn_meshformat PRIVATE CHAINDYN_MESHCONV_BUILD_PATH="$<TARGET_FILE:chaindyn-meshconv>")
add_dependencies(chaindyn_meshformat chaindyn-meshconv)
