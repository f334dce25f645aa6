# sprout_ingest: sweeps into the store, a chunk at a time as they are expanded (the store rows of expanded jobs).
add_library(sprout_ingest src/sweep_store.cpp)
target_include_directories(sprout_ingest PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_ingest PUBLIC sprout_store sprout_sweep sprout_protocol sprout_util)
