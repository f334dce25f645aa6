# sprout_search: the searches' decisions (successive halving, stage-wise races) and standings, from what is stored,
# with sprout_report's rankings; promoted jobs go in through sprout_ingest.
add_library(sprout_search src/search.cpp)
target_include_directories(sprout_search PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_search PUBLIC sprout_ingest sprout_report sprout_store sprout_sweep sprout_protocol sprout_util
                                    PRIVATE spdlog::spdlog)
