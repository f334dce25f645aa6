# sprout_broker: the coordinator's ROUTER loop over the store and its lease state machine; sweeps come in through
# sprout_ingest, the searches decide in sprout_search, STATUS is counted by sprout_status.
add_library(sprout_broker src/broker.cpp)
target_include_directories(sprout_broker PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_broker PUBLIC sprout_channel sprout_ingest sprout_search sprout_status sprout_store sprout_sweep
                                    sprout_protocol sprout_util)
