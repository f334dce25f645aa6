# sprout_status: what STATUS, `sprout status` and the dashboard show: the sweeps' counts (on a thread of their own
# for the broker), the live board of workers and throughput, and the status body.
add_library(sprout_status src/status.cpp src/status_reader.cpp)
target_include_directories(sprout_status PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_status PUBLIC sprout_store sprout_util PRIVATE spdlog::spdlog)
