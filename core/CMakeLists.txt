# chaindyn_core: the dynamics of open chains. Eigen only (no urdfdom, HTTP, JSON, GL).
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(chaindyn_core ${CORE_SOURCES})
add_library(chaindyn::core ALIAS chaindyn_core)
target_include_directories(chaindyn_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(chaindyn_core PUBLIC Eigen3::Eigen)
set_target_properties(chaindyn_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Batched dynamics (core/batch.hpp): one kernel per instruction set, picked at run time, so the
# portable build still uses AVX2 / AVX-512 where the CPU has them. Only these two files get the
# -m flags, and they include no Eigen (core/batch_kernel.hpp says why). sin/cos of a vector of
# lanes come from glibc's libmvec.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/batch_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/batch_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-mavx2;-mfma")
  target_compile_definitions(chaindyn_core PRIVATE CHAINDYN_BATCH_X86=1)
  target_link_libraries(chaindyn_core PRIVATE mvec)
endif()

# -DCHAINDYN_NATIVE=ON with GCC: -march=native tunes for the newest CPU GCC knows (GCC 12:
# znver3 on a Zen 4/5), and with that cost model and AVX-512 available the SLP vectoriser packs
# the 3-vector blocks of the single-state recursions (SE3::AdInv / AdInvT, BodyInertia products,
# the joint placement) into wide vectors joined by shuffles: InverseDynamics ran 21-35 % slower
# than the portable x86-64-v2 build. Generic tuning with 128-bit preferred vectors keeps the
# portable build's code shape with the native instruction set (the same ISA and the same Eigen
# configuration: no type's layout changes). Measured in docs/benchmarks.md: ID as fast as
# portable, the CRBA ~10 % faster than either default, the ABA unchanged.
if(CHAINDYN_NATIVE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  foreach(f inverse_dynamics.cpp mass_matrix.cpp forward_dynamics.cpp)
    set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/${f} PROPERTIES COMPILE_OPTIONS
                                "-mtune=generic;-mprefer-vector-width=128")
  endforeach()
endif()
