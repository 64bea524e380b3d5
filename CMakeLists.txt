cmake_minimum_required(VERSION 3.22)
project(uavcov VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Bit-identical results across processes and hosts need the same floating-point
# evaluation everywhere: no fused multiply-add contraction, no fast-math.
add_compile_options(-Wall -Wextra -Wpedantic -ffp-contract=off -fno-fast-math)

include(CheckIPOSupported)
check_ipo_supported(RESULT UAVCOV_IPO OUTPUT UAVCOV_IPO_MSG LANGUAGES CXX)
if(UAVCOV_IPO AND CMAKE_BUILD_TYPE STREQUAL "Release")
  set(CMAKE_INTERPROCEDURAL_OPTIMIZATION ON)
endif()

# The static libraries are linked into the Python module (tools/python) too.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# All binaries land at the top of the build tree: build/uavcov, build/uavcov_tests.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
# Debian's interpreter (/usr/bin/python3, with python3-numpy and python3-pytest) unless one is
# named: the Python module (tools/python) is built for it and its tests run under it.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)

add_subdirectory(common)
add_subdirectory(idl)
add_subdirectory(world)
add_subdirectory(agent)
add_subdirectory(tools)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
