# sprout_report: median/quartile aggregation of learning curves, rankings and figures (data and SVG).
# Layer 2 beside the store it reads: links store, sweep (plan labels), protocol and util; no Eigen, ODE or agents.
file(GLOB SPROUT_REPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(sprout_report ${SPROUT_REPORT_SOURCES})
target_include_directories(sprout_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(Threads REQUIRED)
target_link_libraries(sprout_report PUBLIC sprout_store sprout_sweep sprout_protocol sprout_util PRIVATE Threads::Threads)
