add_library(sprout_util src/error.cpp src/rng.cpp src/seed.cpp src/log.cpp src/build_info.cpp src/sha256.cpp src/files.cpp src/state_archive.cpp)
target_include_directories(sprout_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sprout_util PUBLIC spdlog::spdlog PRIVATE PkgConfig::SODIUM)
if(SPROUT_SCALAR STREQUAL "float")
  target_compile_definitions(sprout_util PUBLIC SPROUT_SCALAR_FLOAT=1)
endif()
target_compile_definitions(sprout_util PRIVATE
  SPROUT_VERSION="${PROJECT_VERSION}" SPROUT_GIT_REV="${SPROUT_GIT_REV}" SPROUT_ISA="${SPROUT_ISA}"
  SPROUT_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
