# sprout_worker_client: the stateless worker (ZeroMQ DEALER, one runner process per job).
add_library(sprout_worker_client src/client.cpp src/job_process.cpp)
target_include_directories(sprout_worker_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_worker_client PUBLIC sprout_runner sprout_channel sprout_protocol sprout_util)
