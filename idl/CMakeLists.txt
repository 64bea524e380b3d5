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
# The build id of the contract (trust.h): version, commit (taken at every build, with
# "-dirty" for uncommitted changes: build_id.cmake), compiler.
set(UAVCOV_BUILD_ID_H ${CMAKE_CURRENT_BINARY_DIR}/gen_build_id/uavcov_build_id.h)
add_custom_target(uavcov_build_id
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${UAVCOV_BUILD_ID_H}
          "-DREST=uavcov ${PROJECT_VERSION} @COMMIT@ ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${CMAKE_BUILD_TYPE}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/build_id.cmake
  BYPRODUCTS ${UAVCOV_BUILD_ID_H}
  COMMENT "uavcov build id")
add_library(uavcov_dds STATIC src/bus.cpp src/convert.cpp src/raw.cpp src/follower.cpp src/process.cpp src/security.cpp src/topics.cpp src/trust.cpp)
add_dependencies(uavcov_dds uavcov_build_id)
target_include_directories(uavcov_dds PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/gen_build_id)
target_include_directories(uavcov_dds PUBLIC include)
target_link_libraries(uavcov_dds PUBLIC uavcov_msgs uavcov_core spdlog::spdlog OpenSSL::Crypto)
