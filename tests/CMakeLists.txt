find_package(Catch2 2 REQUIRED)
include(Catch)

# Tests mirror common/src file by file; test_cli runs the built `uavcov` binary.
add_executable(uavcov_tests
  main.cpp
  test_rng.cpp
  test_scenario.cpp
  test_grid.cpp
  test_actions.cpp
  test_motion.cpp
  test_reward.cpp
  test_decision.cpp
  test_world.cpp
  test_engine.cpp
  test_qtable.cpp
  test_learners.cpp
  test_persist.cpp
  test_training.cpp
  test_cli.cpp
  test_dds.cpp
  test_convert.cpp
)
target_link_libraries(uavcov_tests PRIVATE uavcov_core uavcov_dds Catch2::Catch2 nlohmann_json::nlohmann_json)
target_compile_definitions(uavcov_tests PRIVATE
  UAVCOV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  UAVCOV_BIN="$<TARGET_FILE:uavcov>")
add_dependencies(uavcov_tests uavcov)
catch_discover_tests(uavcov_tests)

# Three network namespaces as three hosts (root only; skipped otherwise).
add_test(NAME netns_multihost
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/netns_multihost.sh $<TARGET_FILE:uavcov> ${PROJECT_SOURCE_DIR})
set_tests_properties(netns_multihost PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
