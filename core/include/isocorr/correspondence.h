// The whole method: initial bijection of extremities, genetic algorithm over the samples,
// optional adaptive sampling. Entry points for prepared meshes (the usual path), for sample
// sets given as distance matrices (GA only), and for two meshes in memory.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "isocorr/adaptive_sampling.h"
#include "isocorr/bijection_selection.h"
#include "isocorr/distance_scale.h"
#include "isocorr/genetic_algorithm.h"
#include "isocorr/initial_bijection.h"
#include "isocorr/mesh.h"
#include "isocorr/progress.h"
#include "isocorr/sample_set.h"
#include "isocorr/shape_preparation.h"
#include "isocorr/status.h"

namespace isocorr {

struct MatchOptions {
  std::size_t samples = 100;       // N
  std::uint64_t seed = 1;          // every random choice derives from it
  bool adaptive = true;            // run adaptive sampling after the GA (needs meshes)
  double tau = 0.125;              // descriptor compatibility threshold (paper)
  InitialBijectionOptions initial;
  GaOptions ga;                    // population 0 = 10 N
  // alpha 0.1: with distances at the area scale (distance_scale below) the even-spacing term
  // has less to correct; benchmark seeds 1-5 mean D_grd 0.0199 (alpha 0.25) -> 0.0192, largest
  // share of a pair's matches off by more than 0.1 5% on every seed -> 3-6% (docs/algorithm.md).
  AdaptiveSamplingOptions adaptive_sampling{.alpha = 0.1, .search_radius = 0.05};
  SelectionOptions selection;      // choosing phi among its alternatives (tau, threads and
                                   // adaptive sampling are taken from the fields above)
  std::uint32_t refinement_rounds = 5;  // assignment rounds polishing the GA's elite (0: off)
  // sigma of the locality weights (locality_weights.h) used by the polishing rounds and adaptive
  // sampling, normalised geodesic units; 0 weighs all sample pairs alike (the paper's Eq. 2).
  double locality = 0.2;
  // Adaptive sampling in stages: one run per sigma listed here (0: all pairs alike, Eq. 5 as in
  // the paper), each from where the last stopped, then the final run with `locality`. A uniform
  // stage first pulls back regions the GA placed coherently off (locality weights barely resist a
  // shift of a whole region): benchmark mean D_grd 0.0234 -> 0.0224 with {0}, but one TOSCA pair
  // then has 5% of matches off by more than 0.1 on every seed (3% without), so it is not the
  // default (docs/algorithm.md). Empty: the final run only.
  std::vector<double> adaptive_stages;
  // Before adaptive sampling, re-assign all matches at once onto about candidate_factor x N
  // evenly spread target vertices (candidate_refinement.h; vertex clustering picks them), at
  // most candidate_rounds times. 0: off (the GA's target samples go to adaptive sampling).
  // Benchmark mean D_grd 0.0234 -> 0.0217 (seeds 2, 3: 0.0233 -> 0.0216, 0.0240 -> 0.0218), no
  // match off by more than 0.2 on any pair (three pairs before); factors 3 and 4 gave 0.0226
  // and 0.0220 (docs/algorithm.md).
  std::uint32_t candidate_factor = 2;
  std::uint32_t candidate_rounds = 5;
  // How the two shapes' distances are compared (distance_scale.h): kArea rescales the target's
  // so that both surfaces have the same area, for φ, the GA and adaptive sampling (reported
  // D_iso stays the paper's, each shape by its own diameter). Benchmark mean D_grd 0.0210 ->
  // 0.0195 (docs/algorithm.md); kDiameter is the paper's normalisation.
  DistanceScale distance_scale = DistanceScale::kArea;
  // Re-assignment then adaptive sampling, this many times (the second pass moves regions the
  // first left coherently off): benchmark mean D_grd 0.0217 -> 0.0210 with 2 (seeds 2, 3:
  // 0.0216 -> 0.0209, 0.0218 -> 0.0213; 3 cycles: 0.0209), +0.3 s a pair (docs/algorithm.md).
  std::uint32_t adaptive_cycles = 2;
  double outlier_factor = 0;       // > 0: mark matches with d_iso above this x the mean (3 in the
                                   // author's code); 0 keeps every match unmarked
  unsigned threads = 0;            // 0 = one per hardware thread; results do not depend on it
  // Used by match_meshes / prepare_pair callers. Hybrid: no flipped benchmark pair on three
  // seeds, against one or two with edge paths alone (docs/algorithm.md).
  GeodesicMethod geodesics = GeodesicMethod::kHybrid;
  // Landmarks only: stop after the initial bijection (its alternatives resolved as usual) and
  // return its extremity samples, each matched as in the chosen alternative's refined map
  // (usually phi itself); no GA, no adaptive sampling. Large meshes: on coarse copies
  // (prepare_landmark_shape), ids still the meshes' own.
  bool landmarks_only = false;
};

// Checks option ranges; kInvalidArgument naming the option.
Status validate_options(const MatchOptions& options);

// Peak memory (bytes) of match_meshes on meshes of these vertex counts, estimated from the
// data structures it builds: per mesh the parse and the mesh, edge graph, normals and areas
// (~800 bytes a vertex) and 4 (max(N, 100) + N) bytes a vertex of distance rows (with the heat
// method's factors another ~1000, under hybrid also its N rows; 4 N bytes a target vertex for the
// rows the re-assignment onto candidates keeps while it tries a round); the GA's two
// generations of P = 10 N permutations (8 P N bytes); the sample matrices; 24 MiB of process.
// Measured peak RSS of `isocorr match` is 0.81-1.02x of it (TOSCA, SCAPE, FAUST, N 100-300). O(1).
std::size_t estimate_match_bytes(std::size_t source_vertices, std::size_t target_vertices,
                                 const MatchOptions& options);

struct Match {
  std::uint32_t sample = 0;  // index of the source sample (row of PreparedShape::rows)
  std::uint32_t source_vertex = 0;
  std::uint32_t target_vertex = 0;
  double d_iso = 0;  // this match's contribution (Eq. 2 over all other matches); a confidence
  bool outlier = false;  // d_iso above MatchOptions::outlier_factor x the mean (outliers.h)
};

struct PhaseTimes {
  double loading = 0, geodesics = 0, initial_bijection = 0, genetic_algorithm = 0,
         adaptive_sampling = 0, total = 0;  // seconds
};

// One alternative of the initial bijection that reached the final choice (screening).
struct ScreenedAlternative {
  std::size_t alternative = 0;       // index among the scored alternatives (0: the small GA's best)
  double refined_d_iso = 0;          // D_iso of the map it leads to, before screening
  double weighted_d_iso = 0;         // locality-weighted D_iso of its map (the ranking score)
  double screened_d_iso = std::numeric_limits<double>::quiet_NaN();  // after the short AS run
  double orientation = std::numeric_limits<double>::quiet_NaN();     // of the screened map
  double area_mismatch = std::numeric_limits<double>::quiet_NaN();   // disk-area profiles, screened map
  bool chosen = false;
  std::vector<std::uint32_t> target_vertices;  // screened map, one per source sample (may be empty)
};

struct MatchResult {
  std::vector<Match> matches;        // one per source sample, in sampling order
  // The GA's (refined) map before adaptive sampling: target sample index of each match.
  std::vector<std::uint32_t> ga_target_samples;
  double d_iso = 0;                  // Eq. 1 over the final map
  double ga_d_iso = 0;               // Eq. 1 over the GA's (refined) map, before adaptive sampling
  double paper_ga_d_iso = 0;         // Eq. 1 over the GA's elite as the paper's GA leaves it
  std::vector<std::pair<std::uint32_t, std::uint32_t>> initial_bijection;  // vertex ids
  double initial_bijection_d_iso = 0;
  std::uint32_t initial_generations = 0;
  std::size_t initial_alternatives = 0;  // candidates for phi that were scored
  std::size_t chosen_alternative = 0;    // 0 = the small GA's own best
  bool orientation_used = false;         // both meshes had trusted orientations
  // A distinct alternative map (typically a symmetric flip) fitted almost as well: the map may
  // be mirrored and deserves a check. runner_up_gap is the relative D_iso gap (inf: none).
  bool ambiguous_symmetry = false;
  double runner_up_gap = std::numeric_limits<double>::infinity();
  // The finalists were screened by short adaptive-sampling runs because their unscreened
  // scores were ambiguous (SelectionOptions::ambiguous_screening_sweeps).
  bool screened_because_ambiguous = false;
  std::vector<ScreenedAlternative> alternatives;  // the finalists, best pre-screening score first
  // Share of local neighbour triples whose turning sense the final map keeps (~1 correct,
  // ~0 mirrored); NaN when orientation is unknown.
  double orientation_score = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::string> warnings;
  std::uint32_t generations = 0;     // GA generations
  std::string ga_stop;               // which Fig. 6 rule ended the GA
  double ga_fitness = 0;             // elite fitness (1 - D_iso with phi' = phi)
  bool adaptive = false;
  std::uint32_t adaptive_sweeps = 0, adaptive_moves = 0;
  std::uint32_t candidate_rounds = 0, candidate_moves = 0;  // candidate_refinement.h, before it
  // The distance scale used (distance_scale.h): "area" or "diameter" (asked, or fallen back to
  // with a warning), and the factor target distances were divided by (1 under "diameter").
  std::string distance_scale = "diameter";
  double distance_scale_ratio = 1.0;
  std::uint64_t seed = 0;
  std::size_t samples = 0;
  double outlier_factor = 0;         // as asked; 0 = no outlier marking
  std::size_t outliers = 0;          // matches marked as outliers
  PhaseTimes times;
};

// GA (and, when options.adaptive, adaptive sampling) on two prepared shapes. `final_target_rows`
// (optional) receives the geodesic rows of the final target vertices, in match order, for an
// evaluation without further Dijkstra runs. Fails with kInvalidArgument (bad options, sample
// counts differ, a coarse landmarks shape without landmarks_only), kCancelled or
// kDeadlineExceeded. Vertex ids in the result are always the original meshes'.
Result<MatchResult> match_prepared(const PreparedShape& source, const PreparedShape& target,
                                   const MatchOptions& options, ProgressSink* progress = nullptr,
                                   const CancelToken* cancel = nullptr,
                                   GeodesicRows* final_target_rows = nullptr);

// GA only, from sample sets (e.g. cached geodesic matrices). options.adaptive must be false.
Result<MatchResult> match_sample_sets(const SampleSet& source, const SampleSet& target,
                                      const MatchOptions& options, ProgressSink* progress = nullptr,
                                      const CancelToken* cancel = nullptr);

// Prepares both meshes (in parallel) and matches them; reports the geodesics phase.
Result<MatchResult> match_meshes(TriangleMesh source, TriangleMesh target, const MatchOptions& options,
                                 ProgressSink* progress = nullptr, const CancelToken* cancel = nullptr);

// Prepares two meshes on up to two threads, reporting the geodesics phase to `progress`;
// with `landmarks`, by prepare_landmark_shape (coarse copies of large meshes).
Result<std::pair<PreparedShape, PreparedShape>> prepare_pair(TriangleMesh source, TriangleMesh target,
                                                             std::size_t n_samples, unsigned threads,
                                                             ProgressSink* progress,
                                                             const CancelToken* cancel,
                                                             GeodesicMethod method = GeodesicMethod::kDijkstra,
                                                             bool landmarks = false);

}  // namespace isocorr
