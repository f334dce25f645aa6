add_library(sprout_nn INTERFACE)
target_include_directories(sprout_nn INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_nn INTERFACE sprout_util Eigen3::Eigen)
