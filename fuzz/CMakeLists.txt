# chaindyn fuzz targets (libFuzzer). Not part of the default build: the top-level option
# CHAINDYN_FUZZ (OFF by default) adds this folder and compiles every part with libFuzzer's
# coverage instrumentation (-fsanitize=fuzzer-no-link). Use scripts/fuzz.sh, which configures
# build-fuzz/ with clang, -DCHAINDYN_FUZZ=ON -DCHAINDYN_SANITIZE=ON (ASan + UBSan), builds only
# these targets and runs each on its seed corpus in fuzz/corpus/<target>/. docs/fuzzing.md.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CHAINDYN_FUZZ needs clang with libFuzzer (CC=clang CXX=clang++; Debian: clang, libclang-rt-14-dev)")
endif()

set(CHAINDYN_FUZZ_TARGETS "")

# chaindyn_fuzzer(<name> SOURCES <files> LIBS <targets> [DEFS <definitions>])
function(chaindyn_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS;DEFS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_compile_definitions(${name} PRIVATE ${F_DEFS})
  # The fuzzer's own TU gets libFuzzer's main; the libraries are instrumented by the top level.
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set(CHAINDYN_FUZZ_TARGETS ${CHAINDYN_FUZZ_TARGETS} ${name} PARENT_SCOPE)
endfunction()

if(TARGET chaindyn::urdf)
  # tinyxml (urdfdom's XML parser, a Debian shared library): the fuzzer's nesting oracle
  chaindyn_fuzzer(fuzz_urdf SOURCES fuzz_urdf.cpp LIBS chaindyn::urdf chaindyn::core tinyxml)
endif()

if(TARGET chaindyn::meshimport)
  # the converter's code in process (chaindyn-meshconv runs it confined); the corpus of _ply is new
  foreach(fmt stl obj dae ply)
    chaindyn_fuzzer(fuzz_mesh_${fmt} SOURCES fuzz_mesh.cpp LIBS chaindyn::meshimport DEFS CHAINDYN_FUZZ_MESH_EXT=".${fmt}")
  endforeach()
  chaindyn_fuzzer(fuzz_meshformat SOURCES fuzz_meshformat.cpp LIBS chaindyn::meshformat)
endif()

if(TARGET chaindyn::api AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_api_request.cpp)
  chaindyn_fuzzer(fuzz_api_request SOURCES fuzz_api_request.cpp LIBS chaindyn::api
                  DEFS CHAINDYN_ROBOTS_DIR="${PROJECT_SOURCE_DIR}/robots")
endif()

# `cmake --build build-fuzz --target fuzz_all` builds every fuzzer and only what they link.
add_custom_target(fuzz_all DEPENDS ${CHAINDYN_FUZZ_TARGETS})
