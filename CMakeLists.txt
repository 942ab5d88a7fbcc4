cmake_minimum_required(VERSION 3.25)
project(chaindyn VERSION 0.1.0 LANGUAGES CXX)

# ---- build type and flags -----------------------------------------------------------
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(CHAINDYN_NATIVE "Compile for the build machine's CPU (-march=native); off for portable images" OFF)
option(CHAINDYN_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(CHAINDYN_BUILD_TESTS "Build the GoogleTest suites" ON)
option(CHAINDYN_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(CHAINDYN_WITH_DART "Compare against DART (libdart-dev) in chaindyn_bench" ON)
option(CHAINDYN_WITH_MUJOCO "Compare against MuJoCo (libmujoco-dev) in chaindyn_bench" ON)
option(CHAINDYN_FUZZ "Build libFuzzer targets (clang)" OFF)
# Warnings as errors: off for users (a newer compiler's new warning must not break their build),
# on in CI, which sets CHAINDYN_WERROR=ON in the environment so that the README's own command
# (run verbatim by CI) builds with it.
set(chaindyn_werror_default OFF)
if(DEFINED ENV{CHAINDYN_WERROR})
  set(chaindyn_werror_default $ENV{CHAINDYN_WERROR})
endif()
option(CHAINDYN_WERROR "Treat compiler warnings as errors (GCC)" ${chaindyn_werror_default})

add_compile_options(-Wall -Wextra -Wpedantic)
if(CHAINDYN_WERROR AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # -Wrestrict stays a warning: GCC 12 reports impossible overlaps inside libstdc++'s
  # char_traits for std::string concatenations after inlining (a false positive of the
  # compiler's range analysis, not of this code).
  add_compile_options(-Werror -Wno-error=restrict)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
if(CHAINDYN_NATIVE)
  add_compile_options(-march=native)
else()
  # x86-64-v2 runs on every x86-64 CPU of the last decade; portable for the container image.
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
    add_compile_options(-march=x86-64-v2)
  endif()
endif()
if(CHAINDYN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Code that must behave differently under the sanitizers (meshconv: no address-space cap) asks this.
  add_compile_definitions(CHAINDYN_SANITIZE=1)
endif()
if(CHAINDYN_FUZZ)  # libFuzzer coverage in every part; the fuzzers themselves: fuzz/CMakeLists.txt
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)

# ---- the parts, bottom-up (arrows only point down, see docs/architecture.md) ----------
# Each part owns its CMakeLists.txt; a part appears in the build once its folder has one.
foreach(part core core/urdf meshconv render api server tools)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()

if(CHAINDYN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(CHAINDYN_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CHAINDYN_FUZZ)
  add_subdirectory(fuzz)
endif()
