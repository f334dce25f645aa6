# sprout_store: the SQLite store (durable queue and results). Layer 2: links only protocol, util and SQLite.
file(GLOB SPROUT_STORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

# schema/*.sql is the one source of the schema; it is embedded at build time so the binary needs no source tree.
file(GLOB SPROUT_SCHEMA_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/schema/*.sql)
set(SPROUT_SCHEMA_CPP ${CMAKE_CURRENT_BINARY_DIR}/schema_embedded.cpp)
add_custom_command(
  OUTPUT ${SPROUT_SCHEMA_CPP}
  COMMAND ${CMAKE_COMMAND} -DSCHEMA_DIR=${PROJECT_SOURCE_DIR}/schema -DOUTPUT=${SPROUT_SCHEMA_CPP}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_schema.cmake
  DEPENDS ${SPROUT_SCHEMA_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_schema.cmake
  COMMENT "Embedding schema/*.sql"
  VERBATIM)

add_library(sprout_store ${SPROUT_STORE_SOURCES} ${SPROUT_SCHEMA_CPP})
target_include_directories(sprout_store PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_store PUBLIC sprout_protocol sprout_util SQLite::SQLite3)
target_compile_definitions(sprout_store PRIVATE SPROUT_SCHEMA_DIR="${PROJECT_SOURCE_DIR}/schema")
