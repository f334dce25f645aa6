# sprout_broker: the coordinator's ROUTER loop over the store.
add_library(sprout_broker src/broker.cpp src/sweep_store.cpp)
target_include_directories(sprout_broker PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_broker PUBLIC sprout_channel sprout_store sprout_sweep sprout_protocol sprout_util)
