# Benchmarks: measured, never asserted. accuracy.py drives the isocorr binary over the
# benchmark pairs; the executables here time single components.
add_executable(isocorr_bench_geodesics geodesics_bench.cpp)
target_link_libraries(isocorr_bench_geodesics PRIVATE isocorr::core CLI11::CLI11 isocorr_warnings)
add_executable(isocorr_bench_adaptive adaptive_bench.cpp)
target_link_libraries(isocorr_bench_adaptive PRIVATE isocorr::core CLI11::CLI11 isocorr_warnings)
add_executable(isocorr_bench_phases phase_cpu_bench.cpp)
target_link_libraries(isocorr_bench_phases PRIVATE isocorr::core CLI11::CLI11 isocorr_warnings)

if(NOT ISOCORR_BUILD_SERVER OR NOT ISOCORR_WITH_GRPC)
  return()
endif()
add_executable(isocorr_bench_service service_bench.cpp)
target_link_libraries(isocorr_bench_service PRIVATE isocorr_server CLI11::CLI11 spdlog::spdlog isocorr_warnings)

add_executable(isocorr_bench_load load_bench.cpp)
target_link_libraries(isocorr_bench_load PRIVATE isocorr::core isocorr::proto_grpc CLI11::CLI11 isocorr_warnings)

add_executable(isocorr_bench_watchers watchers_bench.cpp)
target_link_libraries(isocorr_bench_watchers PRIVATE isocorr::core isocorr::proto_grpc CLI11::CLI11 isocorr_warnings)

add_executable(isocorr_bench_template template_bench.cpp)
target_link_libraries(isocorr_bench_template PRIVATE isocorr::proto_grpc CLI11::CLI11 nlohmann_json::nlohmann_json isocorr_warnings)
