# The `uavcov` command line: one binary, built at build/uavcov.
add_executable(uavcov main.cpp commands.cpp bench.cpp train.cpp roles.cpp bench_dds.cpp progress.cpp batch.cpp)
target_link_libraries(uavcov PRIVATE uavcov_core uavcov_world uavcov_agent CLI11::CLI11 nlohmann_json::nlohmann_json)

# `uavcov plot` runs tools/plot_batch.py of this source tree.
target_compile_definitions(uavcov PRIVATE UAVCOV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
