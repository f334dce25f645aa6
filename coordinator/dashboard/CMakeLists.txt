# sprout_dashboard: the read-only web dashboard and its JSON API (API.md). Beside the broker, not above it: links
# status (the live board), search (the standings), report (aggregation), store, and cpp-httplib.
# Every page file under web/ is embedded: a new one needs no change here (CONFIGURE_DEPENDS sees it).
file(GLOB_RECURSE SPROUT_WEB_NAMES CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/web
     ${CMAKE_CURRENT_SOURCE_DIR}/web/*.html ${CMAKE_CURRENT_SOURCE_DIR}/web/*.js ${CMAKE_CURRENT_SOURCE_DIR}/web/*.css)
list(TRANSFORM SPROUT_WEB_NAMES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/web/ OUTPUT_VARIABLE SPROUT_WEB_FILES)
list(JOIN SPROUT_WEB_NAMES "," SPROUT_WEB_NAME_LIST)  # one -D argument: a list would be split into several
set(SPROUT_WEB_CPP ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
add_custom_command(
  OUTPUT ${SPROUT_WEB_CPP}
  COMMAND ${CMAKE_COMMAND} -DWEB_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web -DWEB_NAMES=${SPROUT_WEB_NAME_LIST}
          -DOUTPUT=${SPROUT_WEB_CPP} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  DEPENDS ${SPROUT_WEB_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  COMMENT "Embedding the dashboard's web files"
  VERBATIM)
add_library(sprout_dashboard src/api.cpp src/api_figure.cpp src/api_gait.cpp src/api_runs.cpp src/server.cpp
                            ${SPROUT_WEB_CPP})
target_include_directories(sprout_dashboard PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_dashboard PUBLIC sprout_status sprout_search sprout_report sprout_store sprout_util
                                       PRIVATE PkgConfig::HTTPLIB spdlog::spdlog)
