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
