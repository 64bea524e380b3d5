# The agent process: one UAV's Brain and learner from common/ behind DDS.
add_library(uavcov_agent STATIC agent_node.cpp)
target_include_directories(uavcov_agent PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(uavcov_agent PUBLIC uavcov_dds)
