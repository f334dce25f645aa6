# sprout_broker: the coordinator's ROUTER loop over the store, and the searches' decisions (with sprout_report's
# rankings).
add_library(sprout_broker src/broker.cpp src/status_reader.cpp src/sweep_store.cpp src/search.cpp)
target_include_directories(sprout_broker PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_broker PUBLIC sprout_channel sprout_report sprout_store sprout_sweep sprout_protocol sprout_util)
