# chaindyn_contact: the narrow phase of contact simulations (contact/detector.hpp) behind core's
# CollisionDetector interface (core/contact.hpp), and the collision shapes of a robot
# (contact/geometry.hpp). The only target that includes FCL and qhull; core/ stays Eigen only.
find_package(fcl REQUIRED)
pkg_check_modules(QHULL_R REQUIRED IMPORTED_TARGET qhull_r)
add_library(chaindyn_contact geometry.cpp detector.cpp)
add_library(chaindyn::contact ALIAS chaindyn_contact)
target_include_directories(chaindyn_contact PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(chaindyn_contact PUBLIC chaindyn::core PRIVATE chaindyn::urdf chaindyn::meshformat fcl PkgConfig::QHULL_R)
set_target_properties(chaindyn_contact PROPERTIES POSITION_INDEPENDENT_CODE ON)
