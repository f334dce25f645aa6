# Benchmarks: bench_<area>, each printing one JSON object on stdout.
file(GLOB SPROUT_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${SPROUT_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_definitions(${name} PRIVATE SPROUT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${name} PRIVATE sprout_report sprout_broker sprout_search sprout_status sprout_ingest sprout_channel sprout_store sprout_runner sprout_agents sprout_nn sprout_envs sprout_protocol sprout_util)
endforeach()
# The dashboard's benchmarks drive Debian's Chromium with the tests' WebDriver client.
foreach(name bench_dashboard bench_coordinator)
  target_link_libraries(${name} PRIVATE sprout_dashboard PkgConfig::HTTPLIB)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endforeach()
