find_package(Catch2 2 REQUIRED)
include(Catch)
add_executable(uavcov_tests
  main.cpp
)
target_link_libraries(uavcov_tests PRIVATE uavcov_core Catch2::Catch2)
catch_discover_tests(uavcov_tests)
