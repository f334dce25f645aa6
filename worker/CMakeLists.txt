add_subdirectory(runner)
add_executable(sprout-worker main/main.cpp)
target_link_libraries(sprout-worker PRIVATE sprout_runner sprout_util CLI11::CLI11)
