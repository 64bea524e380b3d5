# The `uavcov` command line: a library (the tests' roles binary links it too) and one binary,
# built at build/uavcov.
# Recordings (MCAP): the official MCAP C++ writer (third_party/mcap, header-only, zstd from
# Debian), the IDL text and Foxglove's JSON schemas built into the binary.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
set(UAVCOV_ASSET_FILES ${PROJECT_SOURCE_DIR}/idl/uavcov.idl
    ${PROJECT_SOURCE_DIR}/third_party/foxglove-schemas/SceneUpdate.json
    ${PROJECT_SOURCE_DIR}/third_party/foxglove-schemas/Log.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${UAVCOV_ASSET_FILES})
file(READ ${PROJECT_SOURCE_DIR}/idl/uavcov.idl UAVCOV_IDL_TEXT)
file(READ ${PROJECT_SOURCE_DIR}/third_party/foxglove-schemas/SceneUpdate.json UAVCOV_SCENE_SCHEMA)
file(READ ${PROJECT_SOURCE_DIR}/third_party/foxglove-schemas/Log.json UAVCOV_LOG_SCHEMA)
configure_file(recording_assets.h.in ${CMAKE_CURRENT_BINARY_DIR}/gen/recording_assets.h @ONLY)
add_library(uavcov_record STATIC recording.cpp)
target_include_directories(uavcov_record PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(uavcov_record PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_include_directories(uavcov_record SYSTEM PRIVATE ${PROJECT_SOURCE_DIR}/third_party/mcap/include)
target_link_libraries(uavcov_record PUBLIC uavcov_dds nlohmann_json::nlohmann_json PRIVATE PkgConfig::ZSTD)

# `uavcov view`: Debian's cpp-httplib (a compiled library: its pkg-config flags), the page
# built into the binary.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/view.html)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/view.html UAVCOV_VIEW_PAGE)
configure_file(view_page.h.in ${CMAKE_CURRENT_BINARY_DIR}/gen/view_page.h @ONLY)

add_library(uavcov_cli STATIC cli_main.cpp commands.cpp bench.cpp train.cpp roles.cpp bench_dds.cpp progress.cpp batch.cpp compare.cpp recorder.cpp replay.cpp view.cpp)
target_include_directories(uavcov_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(uavcov_cli PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(uavcov_cli PUBLIC uavcov_core uavcov_world uavcov_agent uavcov_record CLI11::CLI11 nlohmann_json::nlohmann_json PRIVATE PkgConfig::HTTPLIB)
# `uavcov plot` runs tools/plot_batch.py of this source tree.
target_compile_definitions(uavcov_cli PRIVATE UAVCOV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(uavcov main.cpp)
target_link_libraries(uavcov PRIVATE uavcov_cli)
