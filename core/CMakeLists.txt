add_library(isocorr_core
  src/refinement/adaptive_sampling.cpp
  src/matching/bijection_selection.cpp
  src/refinement/candidate_refinement.cpp
  src/refinement/coarse_target.cpp
  src/refinement/locality_weights.cpp
  src/matching/partiality.cpp
  src/matching/confidence.cpp
  src/matching/confidence_model.cpp
  src/mesh/vertex_clustering.cpp
  src/matching/correspondence.cpp
  src/ga/correspondence_problem.cpp
  src/ga/crossover.cpp
  src/matching/dense_map.cpp
  src/descriptors/disk_area_profile.cpp
  src/descriptors/local_rigidity.cpp
  src/descriptors/rigid_motion.cpp
  src/descriptors/surface_fit.cpp
  src/geodesics/distance_solver.cpp
  src/mesh/edge_graph.cpp
  src/mesh/mesh_report.cpp
  src/evaluation/evaluation.cpp
  src/sampling/farthest_point_sampling.cpp
  src/ga/genetic_algorithm.cpp
  src/geodesics/heat_geodesics.cpp
  src/geodesics/heat_passes.cpp
  src/geodesics/heat_passes_avx.cpp
  src/render/image.cpp
  src/geodesics/geodesics.cpp
  src/ga/initial_bijection.cpp
  src/refinement/linear_assignment.cpp
  src/matching/match_options.cpp
  src/matching/matcher.cpp
  src/matching/match_space.cpp
  src/matching/restarts.cpp
  src/matching/anchor_hypotheses.cpp
  src/matching/rigid_hypotheses.cpp
  src/matching/landmark_placement.cpp
  src/matching/part_replacement.cpp
  src/mesh/mesh_io.cpp
  src/mesh/mesh_layout.cpp
  src/mesh/ply_binary.cpp
  src/descriptors/orientation.cpp
  src/matching/orientation_consistency.cpp
  src/matching/outliers.cpp
  src/matching/distance_scale.cpp
  src/descriptors/orientation_signature.cpp
  src/util/bulk_allocator.cpp
  src/util/parallel.cpp
  src/mesh/procedural_shapes.cpp
  src/render/render.cpp
  src/evaluation/result_json.cpp
  src/util/progress.cpp
  src/sampling/sample_set.cpp
  src/sampling/distance_bounds.cpp
  src/sampling/shape_preparation.cpp
  src/util/status.cpp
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
target_include_directories(isocorr_core SYSTEM PRIVATE ${NANOFLANN_INCLUDE_DIR})
target_compile_definitions(isocorr_core PRIVATE _USE_MATH_DEFINES)
# The heat method's per-face loops take square roots of positive numbers only: without errno
# handling they vectorise (the results are the same: sqrt is correctly rounded either way).
# Its inner loops are built once more for AVX, picked at run time (heat_passes.h): the same
# operations, so the same results, twice the right-hand sides an instruction.
set_source_files_properties(src/geodesics/heat_geodesics.cpp src/geodesics/heat_passes.cpp
  PROPERTIES COMPILE_OPTIONS -fno-math-errno)
set_source_files_properties(src/geodesics/heat_passes_avx.cpp PROPERTIES COMPILE_OPTIONS "-mavx;-fno-math-errno")
