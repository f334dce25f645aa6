# sprout_protocol: job specs, results, their JSON forms and the env catalogue. Pure data; no Eigen, ODE or network.
add_library(sprout_protocol
  src/catalogue.cpp src/catalogue_test_envs.cpp src/catalogue_ode.cpp
  src/canonical_dump.cpp src/json_read.cpp src/job_fields.cpp src/job_json.cpp src/job_json_write.cpp src/plan.cpp src/result_json.cpp src/result_check.cpp src/transfer_shock.cpp src/messages.cpp src/json_text.cpp)
target_include_directories(sprout_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_protocol PUBLIC sprout_util nlohmann_json::nlohmann_json)
