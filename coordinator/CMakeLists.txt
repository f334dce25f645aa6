# The coordinator side: sweep files and expansion, the SQLite store, and the `sprout` executable.
# `sprout` links no Eigen, ODE, nn, agents or envs (DESIGN.md).
add_subdirectory(sweep)
add_subdirectory(store)
add_subdirectory(report)
add_subdirectory(ingest)
add_subdirectory(status)
add_subdirectory(search)
add_subdirectory(broker)
add_subdirectory(dashboard)
file(GLOB SPROUT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/main/*.cpp)
add_executable(sprout ${SPROUT_CLI_SOURCES})
target_link_libraries(sprout PRIVATE sprout_dashboard sprout_report sprout_broker sprout_search sprout_status sprout_ingest sprout_channel sprout_sweep sprout_store sprout_protocol sprout_util CLI11::CLI11)
