# chaindyn_bench: one Google Benchmark program; every bench/*.cpp is linked into it.
#   bench/dynamics_bench.cpp   main(), the agreement checks, chaindyn's dynamics benchmarks
#   bench/dart_*.cpp           DART 6.12 as a peer (CHAINDYN_WITH_DART, DART's Eigen ABI)
#   bench/mujoco_*.cpp         MuJoCo 2.2.2 as a peer (CHAINDYN_WITH_MUJOCO, libmujoco-dev)
#   bench/urdf_load_bench.cpp  only when the chaindyn::urdf target exists
#   bench/render_bench.cpp     only when the chaindyn::render target exists
# Only dynamics_bench.cpp defines main(); other files register benchmarks with BENCHMARK().
find_package(benchmark REQUIRED)

file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER BENCH_SOURCES EXCLUDE REGEX "/dart_[^/]*\\.cpp$")  # built below, with DART's flags
list(FILTER BENCH_SOURCES EXCLUDE REGEX "/mujoco_[^/]*\\.cpp$")  # built below, if MuJoCo is there
if(NOT TARGET chaindyn::urdf)
  list(FILTER BENCH_SOURCES EXCLUDE REGEX "/urdf_load_bench\\.cpp$")
endif()
if(NOT TARGET chaindyn::render)
  list(FILTER BENCH_SOURCES EXCLUDE REGEX "/render_bench\\.cpp$")
endif()

add_executable(chaindyn_bench ${BENCH_SOURCES})
target_link_libraries(chaindyn_bench PRIVATE chaindyn::core benchmark::benchmark)
# allocs_per_iter (bench/alloc_counter.cpp): malloc, calloc and realloc calls from the statically
# linked code (chaindyn_core, Eigen's inline code) go through counting wrappers.
target_link_options(chaindyn_bench PRIVATE "LINKER:--wrap=malloc,--wrap=calloc,--wrap=realloc")
target_compile_definitions(chaindyn_bench PRIVATE CHAINDYN_ROBOTS_DIR="${PROJECT_SOURCE_DIR}/robots")
if(TARGET chaindyn::urdf)
  target_link_libraries(chaindyn_bench PRIVATE chaindyn::urdf)
  target_compile_definitions(chaindyn_bench PRIVATE CHAINDYN_BENCH_HAVE_URDF=1)
endif()
if(TARGET chaindyn::render)
  target_link_libraries(chaindyn_bench PRIVATE chaindyn::render)
endif()

if(CHAINDYN_WITH_DART)
  pkg_check_modules(DART QUIET dart)
  file(GLOB DART_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dart_*.cpp)
  if(DART_FOUND AND DART_SOURCES)
    # The DART-facing files are a library of their own so that DART's include path and Eigen ABI
    # stay there. Debian's libdart.so is built with 16-byte Eigen alignment: code that includes
    # DART headers must use the same (with -march=native on AVX-512 Eigen would pick 64 bytes
    # and crash in free()). pkg-config's -std=c++11 is not taken: only include dirs and libs.
    add_library(chaindyn_bench_dart STATIC ${DART_SOURCES})
    target_include_directories(chaindyn_bench_dart PRIVATE ${PROJECT_SOURCE_DIR})
    target_include_directories(chaindyn_bench_dart SYSTEM PRIVATE ${DART_INCLUDE_DIRS})
    target_compile_definitions(chaindyn_bench_dart PRIVATE EIGEN_MAX_ALIGN_BYTES=16 EIGEN_MALLOC_ALREADY_ALIGNED=1)
    target_link_libraries(chaindyn_bench_dart PUBLIC ${DART_LINK_LIBRARIES})
    target_link_libraries(chaindyn_bench PRIVATE chaindyn_bench_dart)
    target_compile_definitions(chaindyn_bench PRIVATE CHAINDYN_BENCH_HAVE_DART=1)
  else()
    message(WARNING "CHAINDYN_WITH_DART: pkg-config found no 'dart' (apt: libdart-dev libdart-utils-urdf-dev "
                    "libdart-external-ikfast-dev); chaindyn_bench runs without the DART_* benchmarks")
  endif()
endif()

if(CHAINDYN_WITH_MUJOCO)
  find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
  find_library(MUJOCO_LIBRARY mujoco)
  if(MUJOCO_INCLUDE_DIR AND MUJOCO_LIBRARY)
    target_sources(chaindyn_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/mujoco_peer.cpp)
    target_include_directories(chaindyn_bench SYSTEM PRIVATE ${MUJOCO_INCLUDE_DIR})
    target_link_libraries(chaindyn_bench PRIVATE ${MUJOCO_LIBRARY})
    target_compile_definitions(chaindyn_bench PRIVATE CHAINDYN_BENCH_HAVE_MUJOCO=1)
  else()
    message(WARNING "CHAINDYN_WITH_MUJOCO: no mujoco/mujoco.h or libmujoco (apt: libmujoco-dev); "
                    "chaindyn_bench runs without the MJ_* benchmarks")
  endif()
endif()
