find_package(Catch2 2 REQUIRED)
include(Catch)

# Tests mirror common/src file by file; test_cli runs the built `uavcov` binary.
add_executable(uavcov_tests
  main.cpp
  test_rng.cpp
  test_security.cpp
  test_batch.cpp
  test_scenario.cpp
  test_grid.cpp
  test_actions.cpp
  test_motion.cpp
  test_reward.cpp
  test_decision.cpp
  test_world.cpp
  test_progress.cpp
  test_engine.cpp
  test_qtable.cpp
  test_learners.cpp
  test_persist.cpp
  test_training.cpp
  test_cli.cpp
  test_dds.cpp
  test_convert.cpp
  test_fileio.cpp
  test_golden.cpp
  test_report.cpp
  test_follower.cpp
  test_trust.cpp
  test_faults.cpp
  test_safety.cpp
  test_sweep.cpp
  test_route.cpp
  test_stats.cpp
  test_record.cpp
  test_view.cpp
)
target_link_libraries(uavcov_tests PRIVATE uavcov_cli uavcov_core uavcov_dds uavcov_record Catch2::Catch2 nlohmann_json::nlohmann_json)
# The roles with the tests' own faults, through the seams production code leaves open
# (roles_under_test.cpp; run by `launch --wrap`).
add_executable(uavcov_roles_under_test roles_under_test.cpp)
target_link_libraries(uavcov_roles_under_test PRIVATE uavcov_cli)
target_compile_definitions(uavcov_tests PRIVATE
  UAVCOV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  UAVCOV_BIN="$<TARGET_FILE:uavcov>"
  UAVCOV_ROLES_BIN="$<TARGET_FILE:uavcov_roles_under_test>")
add_dependencies(uavcov_tests uavcov uavcov_roles_under_test)
# Three labels (README, "Tests"): `unit`, the in-process suite (under a minute: ctest -L unit);
# `fleet`, processes over DDS on this host (every Catch2 case tagged [dds]); `host`, network
# namespaces and Slurm (root only, skipped otherwise). Every test has a time-out of its own.
# A test case whose name matches nothing must fail, not pass quietly (--warn NoTests).
# Test cases tagged [serial] watch host-wide state (/dev/shm, processes): they run alone.
catch_discover_tests(uavcov_tests TEST_SPEC "~[dds]~[serial]~[scale]~[scale100]" EXTRA_ARGS --warn NoTests
                     TEST_LIST uavcov_unit_tests PROPERTIES LABELS unit TIMEOUT 60)
# A fleet test's own commands are bounded (timeout 120 around a launch, network.deadline);
# 300 s is the bound of the whole case.
catch_discover_tests(uavcov_tests TEST_SPEC "[dds]~[serial]~[scale]~[scale100]" EXTRA_ARGS --warn NoTests
                     TEST_LIST uavcov_fleet_tests PROPERTIES LABELS fleet TIMEOUT 300)
# CTest splits a name at ';' and treats '[' ']' as list brackets: test names use neither.
add_test(NAME test_names_are_plain
         COMMAND bash -c "! $<TARGET_FILE:uavcov_tests> --list-test-names-only | grep -n '[][;]'")
set_tests_properties(test_names_are_plain PROPERTIES LABELS unit TIMEOUT 60)
# Every test has one of the three labels and a time-out of its own.
add_test(NAME every_test_has_a_label_and_a_timeout
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/labels.py ${CMAKE_BINARY_DIR})
set_tests_properties(every_test_has_a_label_and_a_timeout PROPERTIES LABELS unit TIMEOUT 60)
add_test(NAME serial_host_state COMMAND uavcov_tests "[serial]" --warn NoTests)
set_tests_properties(serial_host_state PROPERTIES RUN_SERIAL TRUE TIMEOUT 300 LABELS fleet)
# [scale]: 40 agent processes at once, ten times: alone, so that nothing else loads the host.
add_test(NAME fleet_40_agents COMMAND uavcov_tests "[scale]" --warn NoTests)
set_tests_properties(fleet_40_agents PROPERTIES RUN_SERIAL TRUE TIMEOUT 900 LABELS fleet)
# [scale100]: 100 agent processes on this one host, alone too.
add_test(NAME fleet_100_agents COMMAND uavcov_tests "[scale100]" --warn NoTests)
set_tests_properties(fleet_100_agents PROPERTIES RUN_SERIAL TRUE TIMEOUT 600 LABELS fleet)

# Three network namespaces as three hosts (root only; skipped otherwise).
add_test(NAME netns_multihost
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/netns_multihost.sh $<TARGET_FILE:uavcov> ${PROJECT_SOURCE_DIR})
set_tests_properties(netns_multihost PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS host)
# 100 agent processes on two namespaced hosts, world and coordinator on a third, a discovery
# server (root only; skipped otherwise): alone, so that nothing else loads the host.
add_test(NAME netns_fleet100
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/netns_fleet100.sh $<TARGET_FILE:uavcov> ${PROJECT_SOURCE_DIR})
set_tests_properties(netns_fleet100 PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE LABELS host)

# A one-node Slurm cluster runs a batch as an array job (root and slurm-wlm only; skipped otherwise).
add_test(NAME slurm_batch
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_batch.sh $<TARGET_FILE:uavcov> ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm_batch PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400 LABELS host)

# The Python module (tools/python, docs/python.md) under Debian's pytest, against the CLI.
add_test(NAME python_module
         COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python UAVCOV_BIN=$<TARGET_FILE:uavcov>
                 ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python --ignore=${CMAKE_CURRENT_SOURCE_DIR}/python/test_outside_agent.py)
set_tests_properties(python_module PROPERTIES LABELS unit TIMEOUT 120)
# An agent process whose decisions are made in Python, in a launched fleet.
add_test(NAME python_fleet
         COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python UAVCOV_BIN=$<TARGET_FILE:uavcov>
                 ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_outside_agent.py)
set_tests_properties(python_fleet PROPERTIES LABELS fleet TIMEOUT 300)
