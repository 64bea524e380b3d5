# The Fast DDS side: topic types generated from uavcov.idl by fastddsgen at build time, and
# the participant/QoS/topic helpers. Only the process mains link this (never uavcov_core).
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(UAVCOV_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(UAVCOV_GEN_FILES ${UAVCOV_GEN}/uavcov.cxx ${UAVCOV_GEN}/uavcov.h
                     ${UAVCOV_GEN}/uavcovPubSubTypes.cxx ${UAVCOV_GEN}/uavcovPubSubTypes.h)
add_custom_command(
  OUTPUT ${UAVCOV_GEN_FILES}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${UAVCOV_GEN}
  COMMAND ${FASTDDSGEN} -replace -d ${UAVCOV_GEN} ${CMAKE_CURRENT_SOURCE_DIR}/uavcov.idl > /dev/null
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/uavcov.idl
  COMMENT "fastddsgen uavcov.idl")

add_library(uavcov_msgs STATIC ${UAVCOV_GEN}/uavcov.cxx ${UAVCOV_GEN}/uavcovPubSubTypes.cxx)
target_include_directories(uavcov_msgs SYSTEM PUBLIC ${UAVCOV_GEN})
target_compile_options(uavcov_msgs PRIVATE -w)
target_link_libraries(uavcov_msgs PUBLIC fastrtps fastcdr)

find_package(spdlog REQUIRED)
find_package(OpenSSL REQUIRED)
# The build id of the contract (trust.h): version, commit, compiler.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE UAVCOV_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT UAVCOV_COMMIT)
  set(UAVCOV_COMMIT "no-git")
endif()
set(UAVCOV_BUILD_ID "uavcov ${PROJECT_VERSION} ${UAVCOV_COMMIT} ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${CMAKE_BUILD_TYPE}")
add_library(uavcov_dds STATIC src/bus.cpp src/convert.cpp src/follower.cpp src/process.cpp src/security.cpp src/trust.cpp)
set_source_files_properties(src/trust.cpp PROPERTIES COMPILE_DEFINITIONS "UAVCOV_BUILD_ID=\"${UAVCOV_BUILD_ID}\"")
target_include_directories(uavcov_dds PUBLIC include)
target_link_libraries(uavcov_dds PUBLIC uavcov_msgs uavcov_core spdlog::spdlog OpenSSL::Crypto)
