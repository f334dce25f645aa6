# One test executable; tests/ mirrors the source tree. New test files are picked up automatically.
file(GLOB_RECURSE SPROUT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(sprout_tests ${SPROUT_TEST_SOURCES})
target_link_libraries(sprout_tests PRIVATE Catch2::Catch2 sprout_report sprout_broker sprout_channel sprout_worker_client sprout_sweep sprout_store sprout_runner sprout_agents sprout_nn sprout_envs
                                           sprout_protocol sprout_util)
target_compile_definitions(sprout_tests PRIVATE
  SPROUT_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SPROUT_WORKER_EXE="$<TARGET_FILE:sprout-worker>" SPROUT_CLI_EXE="$<TARGET_FILE:sprout>")
include(Catch)
catch_discover_tests(sprout_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} PROPERTIES TIMEOUT 600)
