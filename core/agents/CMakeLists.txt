# sprout_agents: DDPG, NFAC(lambda), development plans, the transfer trigger, EWC, the dummy agent.
add_library(sprout_agents src/actor_agent.cpp src/development.cpp src/ewc.cpp src/replay_buffer.cpp src/ddpg.cpp
                          src/nfac.cpp src/dummy_agent.cpp src/factory.cpp)
target_include_directories(sprout_agents PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_agents PUBLIC sprout_nn sprout_protocol sprout_util)
