# chaindyn_api: routes, request parsing/validation, JSON/CBOR/MessagePack out, result store,
# OpenAPI document. The HTTP library appears only here and in server/.
find_package(nlohmann_json 3.11 REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# libarchive reads uploaded package archives (.tar.gz, .zip) from memory (api/storage/archive.hpp).
pkg_check_modules(LIBARCHIVE REQUIRED IMPORTED_TARGET libarchive)
# zlib: the gzip coding of request bodies (api/wire/gzip.hpp).
find_package(ZLIB REQUIRED)

# The wings (docs/architecture.md): http/ (the front, the dispatcher, auth, metrics), wire/ (the
# formats in and out), storage/ (results, jobs, robots, durable files), endpoints/ (the routes by
# family); route.hpp and limits.* at the top are what all of them share.
file(GLOB API_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/http/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/wire/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/storage/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/endpoints/*.cpp)
add_library(chaindyn_api ${API_SOURCES})
add_library(chaindyn::api ALIAS chaindyn_api)
target_include_directories(chaindyn_api PUBLIC ${PROJECT_SOURCE_DIR})
# PkgConfig::HTTPLIB carries cpp-httplib's pkg-config cflags (-DCPPHTTPLIB_OPENSSL_SUPPORT ...):
# without them Request/ClientImpl have a different layout from the compiled library's.
target_link_libraries(chaindyn_api PUBLIC chaindyn::core chaindyn::urdf chaindyn::render
                                          nlohmann_json::nlohmann_json PkgConfig::HTTPLIB
                                   PRIVATE PkgConfig::LIBARCHIVE ZLIB::ZLIB)
set_target_properties(chaindyn_api PROPERTIES POSITION_INDEPENDENT_CODE ON)
