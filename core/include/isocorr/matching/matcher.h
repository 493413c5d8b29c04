// The matcher: one object per match. Built from two prepared shapes (or two sample sets) and
// the options, it resolves once the space the match runs in — which distances each stage
// uses, the distance scale, coarse-to-original vertex ids — and runs the stages in order:
// the initial bijection phi (with the choice among its alternatives), the GA with its
// polishing, then re-assignment onto candidates and adaptive sampling. Each stage takes its
// own options unchanged; what several stages share travels in one MatchContext.
//
//   auto matcher = Matcher::create(source, target, options);   // validates, resolves the space
//   auto result = matcher->run(progress, cancel);               // all stages
//
// The free functions of correspondence.h are thin layers over it. A Matcher keeps references
// to the shapes or sample sets it was built from: they must outlive it.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "isocorr/matching/bijection_selection.h"
#include "isocorr/matching/distance_scale.h"
#include "isocorr/geodesics/geodesics.h"
#include "isocorr/matching/initial_bijection.h"
#include "isocorr/matching/match_context.h"
#include "isocorr/matching/match_options.h"
#include "isocorr/matching/match_result.h"
#include "isocorr/matching/partiality.h"
#include "isocorr/util/progress.h"
#include "isocorr/sampling/sample_set.h"
#include "isocorr/sampling/shape_preparation.h"
#include "isocorr/util/status.h"

namespace isocorr {

// Which distances each stage of a match reads, decided once from the shapes and options.
//
// phi and its alternatives are chosen on the samples' own (edge-path) distances: source(),
// target(). The GA, its polishing and adaptive sampling run on ga_source(), ga_target(): the
// heat method's distances at the same samples when both shapes carry them (refined(), i.e.
// GeodesicMethod::kHybrid on two meshes the heat method can be trusted on), else the same sets.
// Target-side sets are at the matching's distance scale (distance_scale.h); the plain_* sets
// are the same samples normalised by the target's own diameter, for the D_iso a result reports.
class MatchSpace {
 public:
  // Of two prepared shapes. kInvalidArgument when their sample counts differ, or when a shape
  // was prepared on a coarse copy (prepare_landmark_shape) and `options.landmarks_only` is off.
  // O(V) for the surface areas, plus O(N^2) for rescaled sample sets under the area scale.
  static Result<MatchSpace> of_shapes(const PreparedShape& source, const PreparedShape& target,
                                      const MatchOptions& options);
  // Of two sample sets (e.g. cached geodesic matrices): no shapes, no refinement, the paper's
  // diameter scale. kInvalidArgument when their sizes differ. O(1).
  static Result<MatchSpace> of_sample_sets(const SampleSet& source, const SampleSet& target);

  const PreparedShape* source_shape() const { return source_shape_; }  // null for sample sets
  const PreparedShape* target_shape() const { return target_shape_; }
  bool refined() const { return refined_; }
  // A shape is a coarse copy: its vertex ids map to the mesh's own through original_vertex.
  bool coarse() const { return coarse_; }
  const ScaleChoice& scale() const { return scale_; }
  // Whether one shape is a part of the other (partiality.h; shapes only, else none).
  const Partiality& partiality() const { return partiality_; }
  // The target samples' disk-area profiles when not the shape's own (match_context.h; partial
  // pairs), else null, and the diameter their radii are fractions of.
  const std::shared_ptr<const std::vector<float>>& target_profiles() const { return target_profiles_; }
  double profile_diameter() const { return profile_diameter_; }

  const SampleSet& source() const { return *source_; }
  const SampleSet& target() const { return scaled_target_ ? *scaled_target_ : *target_; }
  const SampleSet& plain_target() const { return *target_; }
  const SampleSet& ga_source() const { return *ga_source_; }
  const SampleSet& ga_target() const { return scaled_ga_target_ ? *scaled_ga_target_ : *ga_target_; }
  const SampleSet& plain_ga_target() const { return *ga_target_; }
  // The target set a result's D_iso is reported on: the paper's (plain_ga_target(), each shape
  // by its own diameter), except for a part and its whole (kUnits), whose diameters differ:
  // ga_target(), both by the part's diameter.
  const SampleSet& reported_ga_target() const {
    return scale_.used == DistanceScale::kUnits ? ga_target() : plain_ga_target();
  }

  // Shapes only. Full rows at the samples of the GA's distances (the refinement's under
  // refined(), else the shapes' own), raw mesh units, sample order; and their diameters.
  const GeodesicRows& ga_source_rows() const;
  const GeodesicRows& ga_target_rows() const;
  double ga_source_diameter() const;
  double ga_target_diameter() const;
  // ga_target_diameter() times the scale on those distances: the target's normaliser while
  // matching (what re-assignment and adaptive sampling divide target distances by).
  double match_diameter() const { return match_diameter_; }
  const DistanceSolver& target_solver() const;  // where new target rows come from

  // The mesh's own vertex id of a vertex of the (possibly coarse) shape. O(1).
  std::uint32_t source_vertex_id(std::uint32_t v) const;
  std::uint32_t target_vertex_id(std::uint32_t v) const;

 private:
  const PreparedShape* source_shape_ = nullptr;
  const PreparedShape* target_shape_ = nullptr;
  const SampleSet* source_ = nullptr;
  const SampleSet* target_ = nullptr;
  const SampleSet* ga_source_ = nullptr;
  const SampleSet* ga_target_ = nullptr;
  std::optional<SampleSet> scaled_target_, scaled_ga_target_;
  bool refined_ = false, coarse_ = false;
  ScaleChoice scale_;
  Partiality partiality_;
  std::shared_ptr<const std::vector<float>> target_profiles_;
  double profile_diameter_ = 0;
  double match_diameter_ = 0;
};

// What the initial-bijection stage hands on: the alternatives of phi and the choice among them.
struct InitialStage {
  InitialBijection phi;
  BijectionChoice choice;
  const BijectionCandidate& chosen() const { return phi.alternatives[choice.chosen]; }
};

// A small part onto its whole is matched with the whole sampled at the part's spacing: N /
// (part area / whole area) samples, at most kMaxWholeSamples x N (the paper's dummy genes, Sec.
// 7.5.2). A part covering at least kResampleAbove of the whole keeps N on both: a range view
// spans the whole body, and N samples on the whole make its map cover both sides rather than
// fold onto one (docs/algorithm.md has the measurements). N itself when there is no part. O(1).
inline constexpr double kResampleAbove = 0.4;
inline constexpr std::size_t kMaxWholeSamples = 4;
std::size_t whole_samples_for(const Partiality& partiality, std::size_t n);

class Matcher {
 public:
  // Validates the options (validate_options) and resolves the space (MatchSpace::of_shapes).
  // A target found to be a part of the source: the space is built the other way round
  // (swapped()). A small part (whole_samples_for > N): the whole is prepared again with M
  // samples, owned by the matcher — M distance runs on it, O(M (V + E) log V), not cancellable,
  // its time counted in the result's total; failures as prepare_shape's.
  // Sample sets: options.adaptive must be off (adaptive sampling needs meshes).
  static Result<Matcher> create(const PreparedShape& source, const PreparedShape& target, MatchOptions options);
  static Result<Matcher> create(const SampleSet& source, const SampleSet& target, MatchOptions options);

  // The space the match runs in. When swapped(), the target was found to be a part of the
  // source (partiality.h) and the match runs from it onto the source: the space's source is the
  // caller's target. Results are always in the caller's direction.
  const MatchSpace& space() const { return space_; }
  bool swapped() const { return swapped_; }
  // Whether a dense map (dense_map.h) can follow this match: kInvalidArgument, saying why and
  // what to do, when swapped() (a dense map from a whole onto its part). O(1).
  Status dense_supported() const;
  const MatchOptions& options() const { return options_; }
  const MatchContext& context() const { return context_; }

  // Every stage, in order, then orientation check and outlier marking. `final_target_rows`
  // (optional, shapes only) receives the rows of the final target vertices of the GA's
  // distances, in match order, for an evaluation without further distance runs (left empty
  // when swapped(): then the matches are one per sample of the target, the part, and their
  // source vertices are the ones adaptive sampling moved). Vertex ids in
  // the result are always the original meshes'. kCancelled / kDeadlineExceeded on a stop
  // request; kInvalidArgument from a stage's checks.
  Result<MatchResult> run(ProgressSink* progress = nullptr, const CancelToken* cancel = nullptr,
                          GeodesicRows* final_target_rows = nullptr) const;

  // The stages, for callers that compose them (run calls them in this order). Each fills its
  // part of `result` and reports its phase to `progress`.
  // phi: the small GA over the extremities, then the choice among its alternatives
  // (bijection_selection.h). O(alternatives N^3) plus any screening runs.
  Result<InitialStage> initial_bijection(MatchResult& result, ProgressSink* progress,
                                         const CancelToken* cancel) const;
  // Landmarks only: the extremity samples matched as in the chosen alternative's weighted map;
  // returns their target sample indices in match order. O(k^2) for k extremities.
  std::vector<std::uint32_t> landmarks(const InitialStage& initial, MatchResult& result) const;
  // The GA from phi, then `refinement_rounds` of polishing; returns the map as the target
  // sample index of each source sample. O(G P N) plus O(rounds N^3).
  Result<std::vector<std::uint32_t>> genetic_algorithm(const InitialStage& initial, MatchResult& result,
                                                       ProgressSink* progress, const CancelToken* cancel) const;
  // Re-assignment onto candidates then adaptive sampling, `adaptive_cycles` times, from the
  // target rows of the current map (match order); returns the final rows and sets the final
  // matches' targets and d_iso. Shapes only. O(cycles (rounds N^2 C + sweeps N (C N + N^2))).
  Result<GeodesicRows> adaptive(GeodesicRows rows, MatchResult& result, ProgressSink* progress,
                                const CancelToken* cancel) const;

 private:
  Matcher(MatchSpace space, MatchOptions options);
  // Vertex ids of coarse copies replaced by the meshes' own, everywhere in the result.
  void to_original_ids(MatchResult& result) const;
  // adaptive() with `cycles` cycles and at most `max_sweeps` sweeps per run (0: as the options
  // say): the short run restarts are ranked by.
  Result<GeodesicRows> adaptive(GeodesicRows rows, MatchResult& result, ProgressSink* progress,
                                const CancelToken* cancel, std::uint32_t cycles, std::uint32_t max_sweeps) const;
  // When swapped(): the result's sides exchanged back to the caller's source -> target.
  void to_caller_direction(MatchResult& result) const;
  // The GA stage from an explicit seed (restarts).
  Result<std::vector<std::uint32_t>> genetic_algorithm(const InitialStage& initial, MatchResult& result,
                                                       ProgressSink* progress, const CancelToken* cancel,
                                                       std::uint64_t seed) const;
  // The alternatives of phi the runs start from: the chosen one, then (restarts) the others.
  std::vector<std::size_t> restart_starts(const InitialStage& initial, bool ambiguous) const;
  // The result's phi fields set to initial's chosen alternative.
  void select_alternative(const InitialStage& initial, MatchResult& result) const;
  // After phi and the GA (or landmarks): shapes and scale into the result, then adaptive
  // sampling and the orientation check; `rows` receives the final target rows in match order
  // when adaptive sampling ran or keep_rows.
  // `ranking`: the short run restarts are ranked by (one cycle, restart_sweeps sweeps).
  Status complete(std::vector<std::uint32_t> pi, MatchResult& result, bool keep_rows, GeodesicRows& rows,
                  ProgressSink* progress, const CancelToken* cancel, bool ranking = false) const;
  // What restarts are ranked by: the locality-weighted D_iso of the final map (from `rows`
  // after adaptive sampling, else on the samples: the same whether or not the caller asked for
  // rows) plus the selection's area term. O(N^2), plus O(N V) for the profiles from rows.
  double objective(const MatchResult& result, const GeodesicRows& rows) const;

  MatchSpace space_;
  MatchOptions options_;
  MatchContext context_;
  bool swapped_ = false;
  std::shared_ptr<const PreparedShape> whole_;  // the whole re-sampled at the part's spacing
  double resample_seconds_ = 0;
  Partiality caller_partiality_;  // when swapped_: the partiality as the caller's pair has it
};

}  // namespace isocorr
