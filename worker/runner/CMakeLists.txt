# sprout_runner: one job -> one result, no network.
add_library(sprout_runner src/runner.cpp src/replay.cpp)
target_include_directories(sprout_runner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_runner PUBLIC sprout_agents sprout_envs sprout_protocol sprout_util)
