add_library(isocorr_core
  src/adaptive_sampling.cpp
  src/bijection_selection.cpp
  src/candidate_refinement.cpp
  src/locality_weights.cpp
  src/vertex_clustering.cpp
  src/correspondence.cpp
  src/correspondence_problem.cpp
  src/crossover.cpp
  src/dense_map.cpp
  src/disk_area_profile.cpp
  src/distance_solver.cpp
  src/edge_graph.cpp
  src/evaluation.cpp
  src/farthest_point_sampling.cpp
  src/genetic_algorithm.cpp
  src/heat_geodesics.cpp
  src/image.cpp
  src/geodesics.cpp
  src/initial_bijection.cpp
  src/linear_assignment.cpp
  src/match_options.cpp
  src/matcher.cpp
  src/mesh_io.cpp
  src/mesh_layout.cpp
  src/orientation.cpp
  src/outliers.cpp
  src/distance_scale.cpp
  src/orientation_signature.cpp
  src/parallel.cpp
  src/procedural_shapes.cpp
  src/render.cpp
  src/result_json.cpp
  src/progress.cpp
  src/sample_set.cpp
  src/shape_preparation.cpp
  src/status.cpp
)
add_library(isocorr::core ALIAS isocorr_core)
target_include_directories(isocorr_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(isocorr_core PUBLIC cxx_std_20)
target_link_libraries(isocorr_core
  PUBLIC Threads::Threads nlohmann_json::nlohmann_json
  PRIVATE OpenMeshCore Eigen3::Eigen PNG::PNG isocorr_warnings)
# OpenMesh's headers trip our stricter warnings; they are system headers to us.
get_target_property(_om_inc OpenMeshCore INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(isocorr_core SYSTEM PRIVATE ${_om_inc})
target_compile_definitions(isocorr_core PRIVATE _USE_MATH_DEFINES)
