cmake_minimum_required(VERSION 3.25)
project(sprout VERSION 0.1.0 LANGUAGES CXX)

# Build type and machine level: results of different builds are never mixed silently, so both enter the build id.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(SPROUT_ISA "x86-64-v3" CACHE STRING "ISA level passed to -march (x86-64, x86-64-v2, x86-64-v3, x86-64-v4, native)")
set(SPROUT_SCALAR "double" CACHE STRING "Scalar type of the neural networks (double or float)")
set_property(CACHE SPROUT_SCALAR PROPERTY STRINGS double float)
option(SPROUT_BUILD_TESTS "Build the test suite" ON)
option(SPROUT_BUILD_BENCH "Build the benchmarks" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
add_compile_options(-Wall -Wextra -march=${SPROUT_ISA})
# Determinism: no fused contractions the compiler may choose differently between translation units.
add_compile_options(-ffp-contract=off)

find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(SQLite3 REQUIRED)
# cpp-httplib (Debian's libcpp-httplib-dev, a shared library) serves the dashboard.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# libsodium (libsodium-dev, which libzmq3-dev brings) hashes canonical job specs into job ids (SHA-256).
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
# cppzmq (header-only zmq.hpp) brings libzmq. Not pkg_check_modules(libzmq): its -isystem cflags land in other
# flags on the first configure only, so a second configure rebuilt everything that includes zmq.hpp.
find_package(cppzmq REQUIRED)
if(SPROUT_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED)
endif()

execute_process(COMMAND git describe --always --dirty --abbrev=12
                WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                OUTPUT_VARIABLE SPROUT_GIT_REV OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT SPROUT_GIT_REV)
  set(SPROUT_GIT_REV "unknown")
endif()

add_subdirectory(core/util)
add_subdirectory(core/nn)
add_subdirectory(core/protocol)
add_subdirectory(envs)
add_subdirectory(core/channel)
add_subdirectory(core/agents)
add_subdirectory(worker)
add_subdirectory(coordinator)

if(SPROUT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SPROUT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
