# One test executable; tests/ mirrors the source tree. New test files are picked up automatically.
file(GLOB_RECURSE SPROUT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(sprout_tests ${SPROUT_TEST_SOURCES})
# Fixtures shared across folders are included by their path under tests/ ("fixtures/cluster_fixture.hpp").
target_include_directories(sprout_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sprout_tests PRIVATE Catch2::Catch2 sprout_dashboard PkgConfig::HTTPLIB sprout_report sprout_broker sprout_search sprout_status sprout_ingest sprout_channel sprout_worker_client sprout_sweep sprout_store sprout_runner sprout_agents sprout_nn sprout_envs
                                           sprout_protocol sprout_util)
target_compile_definitions(sprout_tests PRIVATE
  SPROUT_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SPROUT_WORKER_EXE="$<TARGET_FILE:sprout-worker>" SPROUT_CLI_EXE="$<TARGET_FILE:sprout>")
include(Catch)
catch_discover_tests(sprout_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} PROPERTIES TIMEOUT 600)

# docker/slurm/ on a real single-node Slurm (munged, slurmctld and slurmd of its own): the smoke sweep through a
# worker job array, one task scancelled mid-job. Needs root (skipped otherwise) and takes about 30 s.
add_test(NAME slurm_single_node
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/slurm-test --sprout $<TARGET_FILE:sprout> --worker $<TARGET_FILE:sprout-worker>)
set_tests_properties(slurm_single_node PROPERTIES TIMEOUT 400 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)

# A multi-node Slurm cluster on this machine: four network namespaces on a bridge (slurmctld and the coordinator
# on one, a slurmd on each of the others), a worker array with CURVE and shared checkpoints, and the faults: a slow
# link, a partition, a preemption, the coordinator's node rebooting, a node's power loss. Needs root (skipped
# otherwise) and takes about 90 s.
add_test(NAME slurm_multi_node
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/cluster-test --sprout $<TARGET_FILE:sprout> --worker $<TARGET_FILE:sprout-worker>)
set_tests_properties(slurm_multi_node PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)

# cluster-test's user-space link (scripts/lib/link_emulator.py, for kernels without sch_netem) in its UDP mode on
# loopback: delay, loss and a partition. Needs no root; takes about 3 s.
find_program(SPROUT_PYTHON3 python3 REQUIRED)
add_test(NAME link_emulator COMMAND ${SPROUT_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/link_emulator_test.py)
set_tests_properties(link_emulator PROPERTIES TIMEOUT 60)

# The images and docker/compose.yaml with podman-compose and CURVE keys: the smoke sweep in a coordinator and two
# worker containers, the images' contents, a restart. Needs root and the images (docker/build-images, which
# .ci/run runs first); skipped otherwise. Takes about a minute.
add_test(NAME containers COMMAND ${PROJECT_SOURCE_DIR}/docker/container-test)
set_tests_properties(containers PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
