# sprout_nn: layers, the MLP with developmental layers, Adam. Eigen; scalar type from SPROUT_SCALAR.
add_library(sprout_nn src/dense.cpp src/activation.cpp src/batch_norm.cpp src/developmental_layer.cpp src/mlp.cpp src/adam.cpp)
target_include_directories(sprout_nn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_nn PUBLIC sprout_util Eigen3::Eigen)
