# chaindyn_urdf: URDF -> chaindyn::Model, mesh URI resolution. The only target that includes
# urdfdom (and its TinyXML); core/ stays Eigen only.
find_package(urdfdom REQUIRED)
file(GLOB URDF_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(chaindyn_urdf ${URDF_SOURCES})
add_library(chaindyn::urdf ALIAS chaindyn_urdf)
target_link_libraries(chaindyn_urdf PUBLIC chaindyn::core PRIVATE urdfdom::urdfdom_model)
set_target_properties(chaindyn_urdf PROPERTIES POSITION_INDEPENDENT_CODE ON)
