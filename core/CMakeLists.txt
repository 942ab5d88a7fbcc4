# chaindyn_core: the dynamics of open chains. Eigen only (no urdfdom, HTTP, JSON, GL).
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(chaindyn_core ${CORE_SOURCES})
add_library(chaindyn::core ALIAS chaindyn_core)
target_include_directories(chaindyn_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(chaindyn_core PUBLIC Eigen3::Eigen)
set_target_properties(chaindyn_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
