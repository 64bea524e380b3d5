# The pure, deterministic core: no DDS, no clock, no global RNG, no logging.
add_library(uavcov_core STATIC
  src/rng.cpp
  src/scenario.cpp
  src/grid.cpp
  src/actions.cpp
  src/motion.cpp
  src/reward.cpp
  src/decision.cpp
  src/agent_core.cpp
  src/qtable.cpp
  src/learners.cpp
  src/persist.cpp
  src/training.cpp
  src/world.cpp
  src/engine.cpp
  src/eval.cpp
  src/report.cpp
  src/fileio.cpp
  src/faults.cpp
  src/safety.cpp
  src/sweep.cpp
  src/route.cpp
  src/stats.cpp
  src/network.cpp
)
target_include_directories(uavcov_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(uavcov_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE yaml-cpp)
