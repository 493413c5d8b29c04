find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

add_executable(isocorr_core_tests
  core/refinement/adaptive_sampling_test.cpp
  core/matching/bijection_selection_test.cpp
  core/mesh/edge_graph_test.cpp
  core/mesh/mesh_report_test.cpp
  core/ga/initial_bijection_test.cpp
  core/util/random_test.cpp
  core/sampling/shape_preparation_test.cpp
  core/refinement/candidate_refinement_test.cpp
  core/refinement/coarse_target_test.cpp
  core/matching/correspondence_test.cpp
  core/matching/matcher_test.cpp
  core/matching/anchor_hypotheses_test.cpp
  core/matching/landmark_placement_test.cpp
  core/matching/part_replacement_test.cpp
  core/matching/rigid_hypotheses_test.cpp
  core/matching/match_options_test.cpp
  core/evaluation/result_json_test.cpp
  core/ga/crossover_test.cpp
  core/matching/dense_map_test.cpp
  core/descriptors/disk_area_profile_test.cpp
  core/descriptors/local_rigidity_test.cpp
  core/descriptors/surface_fit_test.cpp
  core/evaluation/evaluation_test.cpp
  core/sampling/farthest_point_sampling_test.cpp
  core/ga/genetic_algorithm_test.cpp
  core/geodesics/heat_geodesics_test.cpp
  core/geodesics/heat_passes_test.cpp
  core/geodesics/geodesics_test.cpp
  core/refinement/linear_assignment_test.cpp
  core/mesh/mesh_io_test.cpp
  core/mesh/mesh_layout_test.cpp
  core/mesh/ply_binary_test.cpp
  core/descriptors/orientation_test.cpp
  core/matching/outliers_test.cpp
  core/util/parallel_test.cpp
  core/util/bulk_allocator_test.cpp
  core/matching/distance_scale_test.cpp
  core/refinement/locality_weights_test.cpp
  core/matching/partiality_test.cpp
  core/matching/confidence_test.cpp
  core/matching/partial_matching_test.cpp
  core/mesh/vertex_clustering_test.cpp
  core/real_data_test.cpp
  core/regression_corpus_test.cpp
  core/render/render_test.cpp
  core/sampling/sample_set_test.cpp
  core/sampling/distance_bounds_test.cpp
)
target_link_libraries(isocorr_core_tests PRIVATE isocorr::core GTest::gtest_main isocorr_warnings)
target_include_directories(isocorr_core_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/core)
# heat_passes.h: core's private kernels, tested build against build.
target_include_directories(isocorr_core_tests PRIVATE ${PROJECT_SOURCE_DIR}/core/src/geodesics)
target_compile_definitions(isocorr_core_tests PRIVATE
  ISOCORR_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data"
  ISOCORR_REGRESSIONS="${CMAKE_CURRENT_SOURCE_DIR}/regressions")
gtest_discover_tests(isocorr_core_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Core's groups include each other in the order docs/architecture.md gives ("Group order").
find_program(ISOCORR_LAYERING_PYTHON3 python3 REQUIRED)
add_test(NAME Core.GroupsIncludeOnlyEarlierGroups
         COMMAND ${ISOCORR_LAYERING_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/core/layering_test.py ${CMAKE_SOURCE_DIR})

if(NOT ISOCORR_BUILD_SERVER)
  return()  # the rest runs the job layer, the CLI and the daemon
endif()

# The job layer alone: the manager, the stores and the cache, used directly, linking no gRPC.
add_executable(isocorr_jobs_tests jobs/job_manager_test.cpp jobs/job_store_test.cpp jobs/mesh_store_test.cpp
                                  jobs/fair_share_test.cpp jobs/shared_stores_test.cpp
                                  jobs/request_corpus_test.cpp)
target_link_libraries(isocorr_jobs_tests PRIVATE isocorr::jobs GTest::gtest_main isocorr_warnings)
target_include_directories(isocorr_jobs_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/core)  # test_pairs.h
target_compile_definitions(isocorr_jobs_tests PRIVATE ISOCORR_REGRESSIONS="${CMAKE_CURRENT_SOURCE_DIR}/regressions")
gtest_discover_tests(isocorr_jobs_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
# ... and that it really links none: no libgrpc / libgrpc++ / libgpr among its libraries.
add_test(NAME Jobs.TestsLinkNoGrpc
         COMMAND ${CMAKE_COMMAND} -DBINARY=$<TARGET_FILE:isocorr_jobs_tests> -P ${CMAKE_CURRENT_SOURCE_DIR}/jobs/links_no_grpc.cmake)

if(NOT ISOCORR_WITH_GRPC)
  return()  # the rest runs the CLI and the daemon
endif()

# CLI tests run the real binary.
add_executable(isocorr_cli_tests cli/cli_test.cpp)
target_link_libraries(isocorr_cli_tests PRIVATE isocorr::core GTest::gtest_main nlohmann_json::nlohmann_json isocorr_warnings)
target_compile_definitions(isocorr_cli_tests PRIVATE ISOCORR_BINARY="$<TARGET_FILE:isocorr>")
add_dependencies(isocorr_cli_tests isocorr)
gtest_discover_tests(isocorr_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The CLI's own malloc set-up, in a process of its own (it changes the process's heap).
add_executable(isocorr_heap_tuning_tests cli/heap_tuning_test.cpp)
target_link_libraries(isocorr_heap_tuning_tests PRIVATE isocorr_cli_local GTest::gtest_main isocorr_warnings)
target_include_directories(isocorr_heap_tuning_tests PRIVATE ${PROJECT_SOURCE_DIR}/client/src)
gtest_discover_tests(isocorr_heap_tuning_tests DISCOVERY_TIMEOUT 60)

# Service tests start the real daemon (and some the client) as child processes.
function(isocorr_process_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE isocorr::core isocorr::schema isocorr::proto_grpc GTest::gtest_main nlohmann_json::nlohmann_json
                                        isocorr_warnings)
  target_compile_definitions(${name} PRIVATE ISOCORRD_BINARY="$<TARGET_FILE:isocorrd>"
                                             ISOCORR_BINARY="$<TARGET_FILE:isocorr>"
                                             ISOCORR_REGRESSIONS="${CMAKE_CURRENT_SOURCE_DIR}/regressions")
  add_dependencies(${name} isocorrd isocorr)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()
isocorr_process_test(isocorr_server_tests server/server_test.cpp)
isocorr_process_test(isocorr_client_cli_tests server/client_cli_test.cpp)
isocorr_process_test(isocorr_recovery_tests server/recovery_test.cpp)
isocorr_process_test(isocorr_security_tests server/security_test.cpp)
isocorr_process_test(isocorr_several_servers_tests server/several_servers_test.cpp)
isocorr_process_test(isocorr_metrics_tests server/metrics_test.cpp)
isocorr_process_test(isocorr_upload_tests server/upload_test.cpp)

# Three daemons on one PostgreSQL ($ISOCORR_TEST_DATABASE, from scripts/test.sh): one killed
# while it runs a job, the others finish every job once, with the local match's pairs.
add_test(NAME SharedQueue.ThreeDaemonsOneKilledEveryJobFinishesOnce
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/shared_queue_test.py
                 --isocorrd $<TARGET_FILE:isocorrd> --isocorr $<TARGET_FILE:isocorr>)
set_tests_properties(SharedQueue.ThreeDaemonsOneKilledEveryJobFinishesOnce PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)

# The schema's conversions and the service's error mapping, used directly.
add_executable(isocorr_server_unit_tests server/options_conversion_test.cpp server/result_conversion_test.cpp
                                         server/status_mapping_test.cpp)
target_link_libraries(isocorr_server_unit_tests PRIVATE isocorr_server GTest::gtest_main isocorr_warnings)
gtest_discover_tests(isocorr_server_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The container image, compose file and Kubernetes manifests against the built binaries (no
# container engine needed). Debian's python3 (python3-yaml from scripts/setup.sh).
find_program(ISOCORR_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT ISOCORR_SYSTEM_PYTHON3)
  find_program(ISOCORR_SYSTEM_PYTHON3 python3 REQUIRED)
endif()
add_test(NAME Deploy.ImageComposeAndKubernetesMatchTheBinaries
         COMMAND ${ISOCORR_SYSTEM_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/deploy/check_deploy.py --root ${CMAKE_SOURCE_DIR}
                 --isocorrd $<TARGET_FILE:isocorrd> --isocorr $<TARGET_FILE:isocorr>)
set_tests_properties(Deploy.ImageComposeAndKubernetesMatchTheBinaries PROPERTIES TIMEOUT 120)

# bench/formulas.py (the formulas the benchmark analyses need in Python) against the binary.
add_test(NAME Bench.FormulasAgreeWithCore
         COMMAND ${ISOCORR_SYSTEM_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/bench/formulas_test.py --isocorr $<TARGET_FILE:isocorr>)
set_tests_properties(Bench.FormulasAgreeWithCore PROPERTIES TIMEOUT 120)
# bench/accuracy.py's partial report and bench/make_partial_set.py (two generated pairs when
# ../shared/data is there).
add_test(NAME Bench.PartialReportAndGeneratedPairs
         COMMAND ${ISOCORR_SYSTEM_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/bench/partial_report_test.py)
set_tests_properties(Bench.PartialReportAndGeneratedPairs PROPERTIES TIMEOUT 120)

# The Python client (python/isocorr_client.py) against a real daemon: the protocol as an outside
# client sees it, with stubs generated at build time.
if(TARGET isocorr_python_stubs)
  add_test(NAME Python.ClientAgainstARealDaemon
           COMMAND ${ISOCORR_SYSTEM_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/python/client_test.py
                   --isocorrd $<TARGET_FILE:isocorrd> --isocorr $<TARGET_FILE:isocorr> --stubs ${CMAKE_BINARY_DIR}/python)
  set_tests_properties(Python.ClientAgainstARealDaemon PROPERTIES TIMEOUT 180)
endif()
