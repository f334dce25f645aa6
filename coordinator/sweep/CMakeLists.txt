file(GLOB SPROUT_SWEEP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(sprout_sweep ${SPROUT_SWEEP_SOURCES})
target_include_directories(sprout_sweep PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_sweep PUBLIC sprout_protocol sprout_util)
