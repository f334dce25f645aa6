# sprout_channel: ZeroMQ ROUTER/DEALER sockets for PROTOCOL.md's messages, with CURVE and a ZAP handler.
find_package(Threads REQUIRED)
add_library(sprout_channel src/channel.cpp src/curve.cpp)
target_include_directories(sprout_channel PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_channel PUBLIC sprout_protocol sprout_util cppzmq PRIVATE Threads::Threads)
