# The world and coordinator processes (thin DDS adapters around common/).
add_library(uavcov_world STATIC world_node.cpp coordinator_node.cpp)
target_include_directories(uavcov_world PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(uavcov_world PUBLIC uavcov_dds nlohmann_json::nlohmann_json)
