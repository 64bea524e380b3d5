# The agent process: one UAV's Brain and learner from common/ behind DDS.
add_library(uavcov_agent STATIC agent_node.cpp)
target_link_libraries(uavcov_agent PUBLIC uavcov_dds)
