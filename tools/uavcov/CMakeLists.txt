# The `uavcov` command line: a library (the tests' roles binary links it too) and one binary,
# built at build/uavcov.
add_library(uavcov_cli STATIC cli_main.cpp commands.cpp bench.cpp train.cpp roles.cpp bench_dds.cpp progress.cpp batch.cpp)
target_include_directories(uavcov_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(uavcov_cli PUBLIC uavcov_core uavcov_world uavcov_agent CLI11::CLI11 nlohmann_json::nlohmann_json)
# `uavcov plot` runs tools/plot_batch.py of this source tree.
target_compile_definitions(uavcov_cli PRIVATE UAVCOV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(uavcov main.cpp)
target_link_libraries(uavcov PRIVATE uavcov_cli)
