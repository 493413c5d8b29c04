// What a match returns: the matches and everything the matcher knows about how it found them.
// The one C++ form of the result; the service's JobResult and the CLI's JSON are made from it.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "isocorr/mesh/mesh.h"

namespace isocorr {

// A shape as it was matched: what its mesh held and the maximum geodesic distance its
// distances were normalised by (mesh units). A sample-set match has no report (zeros).
struct MatchedShape {
  MeshReport report;
  double diameter = 0;
};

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
  // The one rule for total: the matcher's own time (set by Matcher::run) plus the caller's
  // loading and preparation, which this records. Call once, after the match. O(1).
  void add_preparation(double loading_seconds, double geodesics_seconds) {
    loading = loading_seconds;
    geodesics = geodesics_seconds;
    total += loading_seconds + geodesics_seconds;
  }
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

// Whether the pair was matched as a part and its whole (partiality.h).
struct PartialReport {
  std::string mode = "auto";    // as asked: auto, on, off
  std::string part = "none";    // which shape is the part: none, source, target
  double source_openness = 0, target_openness = 0;  // boundary length / sqrt(area)
  double area_ratio = 1;        // part area / whole area, mesh units
  std::string reason;           // one sentence
  // Samples of the whole (the full shape's own, vertex ids) that no match lies near: the
  // region the part does not cover. Empty unless part != none and the map was completed.
  std::vector<std::uint32_t> uncovered_vertices;
  // uncovered_vertices' share of the whole's samples (NaN when they were not computed): a right
  // map leaves about 1 - area_ratio of them uncovered, a folded or misplaced one another share.
  double uncovered_share = std::numeric_limits<double>::quiet_NaN();
  // A part's matches over one sample spacing from its boundary, and how many of them have a
  // hole in the map beside them (interior_gaps, partiality.h): a right map has none, a
  // misplaced region leaves one. 0 and 0 for a complete pair or when not computed.
  std::uint32_t interior_matches = 0;
  std::uint32_t gap_matches = 0;
  // A part is matched twice (Matcher::create): the share of its matches on which the two runs'
  // final maps agree (within kAgreementRadius of the whole's diameter), whichever was kept;
  // NaN when there was one run (a complete pair, landmarks, the kept rigid twin of a part
  // under kResampleAbove of the whole's area, whose second run would repeat its first).
  double runs_agreement = std::numeric_limits<double>::quiet_NaN();
  // A part is matched once more from rigid alignments (Matcher::run): "first kept" or "twin
  // kept" ("not run" for a complete pair and landmarks from phi); and the local rigidity of
  // the map that was not kept (NaN when the twin did not run).
  std::string rigid_twin = "not run";
  double other_rigidity = std::numeric_limits<double>::quiet_NaN();
  // Matches of a part moved where its distance bounds fit them (part_replacement.h), over the
  // kept run's final map; 0 for a complete pair.
  std::uint32_t replaced_matches = 0;
};

// One run of the GA and adaptive sampling among the restarts (MatchOptions::restarts).
struct RestartRun {
  std::size_t alternative = 0;  // the alternative of phi it started from
  std::uint64_t ga_seed = 0;    // the seed of its GA (derived from the match's seed)
  double objective = 0;         // locality-weighted D_iso + area term of its final map; lower wins
  double d_iso = 0;             // Eq. 1 over its final map
  double agreement = 1;         // share of its matches within 0.05 (normalised) of the kept run's
};

// Whether the result can be relied on (confidence.h), from what the matcher knows.
struct Confidence {
  bool reliable = true;              // probability >= kReliableProbability
  double score = 1;                  // in [0, 1]: the product of the signals' factors (reasons)
  // Estimated chance that at least 90% of the matches lie within 0.1 of the truth (normalised
  // geodesic error): the calibrated model of confidence_model.h.
  double probability = 1;
  std::vector<std::string> reasons;  // one sentence per signal against the map
};

struct MatchResult {
  std::vector<Match> matches;        // one per source sample, in sampling order
  // The GA's (refined) map before adaptive sampling: target sample index of each match (empty
  // for a part onto its whole, matched on the whole re-sampled: partiality.h).
  std::vector<std::uint32_t> ga_target_samples;
  double d_iso = 0;                  // Eq. 1 over the final map
  double ga_d_iso = 0;               // Eq. 1 over the GA's (refined) map, before adaptive sampling
  double paper_ga_d_iso = 0;         // Eq. 1 over the GA's elite as the paper's GA leaves it
  std::vector<std::pair<std::uint32_t, std::uint32_t>> initial_bijection;  // vertex ids
  double initial_bijection_d_iso = 0;
  std::uint32_t initial_generations = 0;
  // Extremities found on each shape (limb tips, head, tail; initial_bijection.h): phi matches
  // min of the two. Fewer on one side than the other hints that it lost a limb (a partial scan).
  std::uint32_t source_extremities = 0, target_extremities = 0;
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
  // How far the final map's small patches are from moving rigidly (local_rigidity.h: ~0.05-0.2
  // for right maps of bodies, 0.3 and more for maps laid over the wrong region); NaN when the
  // shapes' positions are unknown (sample sets) or the map has too few matches (landmarks).
  double local_rigidity = std::numeric_limits<double>::quiet_NaN();
  // How closely the source's surface around the matches lies on the target's once each patch is
  // moved rigidly where the map puts it (surface_fit.h: median point-to-plane residual in source
  // sample spacings); computed for a part only (a complete pair's confidence does not use it):
  // NaN for a complete pair and when unknown (landmarks from phi, sample sets).
  double surface_fit = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::string> warnings;
  std::uint32_t generations = 0;     // GA generations
  std::string ga_stop;               // which Fig. 6 rule ended the GA
  double ga_fitness = 0;             // elite fitness (1 - D_iso with phi' = phi)
  bool adaptive = false;
  std::uint32_t adaptive_sweeps = 0, adaptive_moves = 0;
  std::uint32_t candidate_rounds = 0, candidate_moves = 0;  // candidate_refinement.h, before it
  // Vertices of the copy of the target that re-assignment and adaptive sampling ran on
  // (coarse_target.h: a target much denser than the source); 0: they ran on the target itself.
  std::size_t coarse_target_vertices = 0;
  // The distance scale used (distance_scale.h): "area" or "diameter" (asked, or fallen back to
  // with a warning), and the factor target distances were divided by (1 under "diameter").
  std::string distance_scale = "diameter";
  double distance_scale_ratio = 1.0;
  std::string geodesics;             // the distances the shapes were prepared with ("" for sample sets)
  MatchedShape source_shape, target_shape;
  std::uint64_t seed = 0;
  std::size_t samples = 0;
  double outlier_factor = 0;         // as asked; 0 = no outlier marking
  std::size_t outliers = 0;          // matches marked as outliers
  PartialReport partial;
  // The runs made (one unless restarted) and which was kept; objective of the kept run.
  std::vector<RestartRun> restarts;
  std::size_t kept_restart = 0;
  double objective = 0;
  Confidence confidence;
  PhaseTimes times;
};

}  // namespace isocorr
