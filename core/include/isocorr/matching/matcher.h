// The matcher: one object per match. Built from two prepared shapes (or two sample sets) and
// the options, it resolves once the space the match runs in — which distances each stage
// uses, the distance scale, coarse-to-original vertex ids — and runs the stages in order:
// the initial bijection phi (with the choice among its alternatives), the GA with its
// polishing, then re-assignment onto candidates and adaptive sampling. Every stage's options
// are resolved once when the matcher is made (the GA's population and length, the adaptive
// runs' sigmas); a stage is called as stage(inputs, options, context), with what several
// stages share in one MatchContext and what a run is at (first sweep, caps) as arguments.
//
//   auto matcher = Matcher::create(source, target, options);   // validates, resolves the space
//   auto result = matcher->run(progress, cancel);               // all stages
//
// The free functions of correspondence.h are thin layers over it. A Matcher keeps references
// to the shapes or sample sets it was built from: they must outlive it.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include "isocorr/ga/genetic_algorithm.h"
#include "isocorr/ga/initial_bijection.h"
#include "isocorr/geodesics/geodesics.h"
#include "isocorr/matching/bijection_selection.h"
#include "isocorr/matching/match_context.h"
#include "isocorr/matching/match_options.h"
#include "isocorr/matching/match_result.h"
#include "isocorr/matching/match_space.h"
#include "isocorr/matching/partiality.h"
#include "isocorr/refinement/candidate_refinement.h"
#include "isocorr/refinement/coarse_target.h"
#include "isocorr/sampling/sample_set.h"
#include "isocorr/sampling/shape_preparation.h"
#include "isocorr/util/progress.h"
#include "isocorr/util/status.h"

namespace isocorr {

// What the initial-bijection stage hands on: the alternatives of phi and the choice among them.
struct InitialStage {
  InitialBijection phi;
  BijectionChoice choice;
  const BijectionCandidate& chosen() const { return phi.alternatives[choice.chosen]; }
};

// Prepares a shape's mesh again with other options (the whole re-sampled at its part's
// spacing: options.samples = M): by default prepare_for_match on a copy of the mesh
// (correspondence.h, the one rule of how a shape is prepared); a service may pass one that
// looks in its cache of prepared shapes first. Failures as prepare_for_match's.
using ShapePreparer = std::function<Result<std::shared_ptr<const PreparedShape>>(
    const PreparedShape& shape, const MatchOptions& options, const CancelToken* cancel)>;

// Besides the shapes and the options, what making a matcher may use. A part's matcher keeps a
// copy and prepares its second run's whole when it runs (run()), so `prepare` and what it
// refers to must outlive the runs as well as create().
struct MatcherSetup {
  const CancelToken* cancel = nullptr;  // stops a re-preparation (kCancelled / kDeadlineExceeded)
  ShapePreparer prepare;                // empty: prepare_for_match
  // A part's match (two runs; for landmarks, a full match) estimated above this many bytes
  // (estimate_part_match_bytes) is refused by create with kResourceExhausted, before anything
  // more is prepared: a limit checked on the pair's vertex counts alone cannot know the pair
  // holds a part. 0: no limit.
  std::size_t max_bytes = 0;
};

// How far Matcher::complete takes a map.
struct Completion {
  // The short run restarts are ranked by: one cycle of re-assignment and adaptive sampling, at
  // most restart_sweeps sweeps per run, no progress events. Otherwise the whole of it.
  bool ranking = false;
  // Return the target rows of the map even when adaptive sampling does not run.
  bool keep_rows = false;
};

class Matcher {
 public:
  // Validates the options (validate_options), resolves the space (MatchSpace::of_shapes) and
  // every stage's options. A target found to be a part of the source: the space is built the
  // other way round (swapped()). A small part (whole_samples_for > N): the whole is prepared
  // again with M samples by `setup.prepare`, owned by the matcher — M distance runs on it,
  // O(M (V + E) log V), stopped by setup.cancel, its time counted in the result's total.
  // A part (not for landmarks): a second matcher of the same pair is made by run(), beside the
  // first run, the whole sampled at the part's spacing whatever the area ratio and phi's
  // alternatives joined by anchored hypotheses (anchor_hypotheses.h); run() runs both (about
  // twice the work). The shapes must outlive the matcher and its runs.
  // Landmarks of a part: both shapes are prepared again by `setup.prepare` as a full match
  // prepares them, from the meshes as given when they were on coarse copies
  // (PreparedShape::full_mesh; O(N (V + E) log V) each, unless the landmarks' distances were
  // asked for and neither was coarse), the full match runs (with at most kPartLandmarkRestarts
  // starts and kPartLandmarkCycles cycles, match_options.h) and its extremities' matches are
  // returned, their d_iso and the result's D_iso those of the full map.
  // A target at least twice as dense as the source (coarse_target.h; options.coarse_target): a
  // copy of it at the source's density is made here for re-assignment and adaptive sampling,
  // O(V + F) plus N edge-path runs on the copy, its time counted in the result's total.
  // Sample sets: options.adaptive must be off (adaptive sampling needs meshes).
  // A part whose match is estimated above setup.max_bytes: kResourceExhausted, naming the sizes.
  static Result<Matcher> create(const PreparedShape& source, const PreparedShape& target, MatchOptions options,
                                const MatcherSetup& setup = {});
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
  // The shared settings every stage gets (no progress sink, no stop request: run sets those).
  const MatchContext& context() const { return context_; }
  // The GA's options as this match runs them: population (10 N: a larger whole adds dummy
  // genes, not chromosomes) and max_generations (ga_generations) resolved.
  const GaOptions& ga_options() const { return ga_; }
  // The copy of a dense target re-assignment and adaptive sampling run on (coarse_target.h),
  // or null when they run on the target itself.
  const CoarseTarget* coarse_target() const { return coarse_target_.get(); }

  // Every stage, in order, then orientation check and outlier marking. With a second matcher
  // (a part), its run's map is kept when both its part_distortion and its objective are lower;
  // then the rigid twin (the same two runs from rigid_hypotheses.h, each keeping the map that
  // fits the whole's surface best: run_rigid_hypotheses) runs, and its map replaces the first
  // when it both fits the surface better (surface_fit.h) and is more nearly rigid
  // (local_rigidity.h). Progress events are the first run's. `final_target_rows`
  // (optional, shapes only) receives the rows of the final target vertices of the GA's
  // distances, in match order, for an evaluation without further distance runs (left empty
  // when swapped(): then the matches are one per sample of the target, the part, and their
  // source vertices are the ones adaptive sampling moved). Vertex ids in
  // the result are always the original meshes'. kCancelled / kDeadlineExceeded on a stop
  // request; kInvalidArgument from a stage's checks.
  Result<MatchResult> run(ProgressSink* progress = nullptr, const CancelToken* cancel = nullptr,
                          GeodesicRows* final_target_rows = nullptr) const;

  // The stages, for callers that compose them (run calls them in this order). Each fills its
  // part of `result` and reports its phase to the run context's progress sink; `run` is
  // context() with the run's progress sink and stop request (run_context).
  MatchContext run_context(ProgressSink* progress, const CancelToken* cancel) const;
  // phi: the small GA over the extremities, then the choice among its alternatives
  // (bijection_selection.h). O(alternatives N^3) plus any screening runs.
  Result<InitialStage> initial_bijection(MatchResult& result, const MatchContext& run) const;
  // Landmarks only: the extremity samples matched as in the chosen alternative's weighted map;
  // returns their target sample indices in match order. O(k^2) for k extremities.
  std::vector<std::uint32_t> landmarks(const InitialStage& initial, MatchResult& result) const;
  // The GA from the chosen phi with the given seed (the GA stream of options.seed for a single
  // run, restart_seed for restarts), then `refinement_rounds` of polishing; returns the map as
  // the target sample index of each source sample. O(G P N) plus O(rounds N^3).
  Result<std::vector<std::uint32_t>> genetic_algorithm(const InitialStage& initial, MatchResult& result,
                                                       std::uint64_t seed, const MatchContext& run) const;
  // After phi and the GA (or landmarks): shapes and scale into the result, then re-assignment
  // and adaptive sampling (as far as `how` says) and the orientation check. Returns the final
  // target rows in match order when adaptive sampling ran or how.keep_rows (else rows without
  // any). O(cycles (rounds N^2 C + sweeps N (C N + N^2))).
  Result<GeodesicRows> complete(std::vector<std::uint32_t> pi, MatchResult& result, Completion how,
                                const MatchContext& run) const;
  // What restarts are ranked by: the locality-weighted D_iso of the final map (from `rows`
  // after adaptive sampling, else on the samples: the same whether or not the caller asked for
  // rows) plus the selection's area term. O(N^2), plus O(N V) for the profiles from rows.
  double objective(const MatchResult& result, const GeodesicRows& rows) const;

 private:
  Matcher(MatchSpace space, MatchOptions options);
  // create() for one space: `variant` samples a part's whole at the part's spacing whatever the
  // area ratio and adds anchored hypotheses of phi (anchor_hypotheses.h); `part_bounds`, the
  // same part's bounds when another space already has them (else computed once, here).
  // `rigid`: phi's alternatives are the part's rigid hypotheses alone (rigid_hypotheses.h).
  static Result<Matcher> create_one(const PreparedShape& source, const PreparedShape& target, MatchOptions options,
                                    const MatcherSetup& setup, bool variant,
                                    std::shared_ptr<const PartBounds> part_bounds, bool rigid);
  // create() but for a part's landmarks: one matcher, and for a part its second run and (unless
  // `rigid`) its rigid twin, both made when run() needs them. A `rigid` twin of a part whose
  // first run already has the whole at the part's spacing gets no second run (it would be the
  // same computation).
  static Result<Matcher> create_part_runs(const PreparedShape& source, const PreparedShape& target,
                                          MatchOptions options, const MatcherSetup& setup, bool rigid);
  // run() without the rigid twin: run_pair, then finish.
  Result<MatchResult> run_once(ProgressSink* progress, const CancelToken* cancel,
                               GeodesicRows* final_target_rows) const;
  // A run (a part's two, the one kept) up to its map's local rigidity, before the map is placed
  // again by the part's bounds and turned to the caller's direction: what finish() needs.
  struct RunPair;
  Result<RunPair> run_pair(ProgressSink* progress, const CancelToken* cancel, bool want_rows) const;
  // The kept map of `pair` placed again by the part's bounds (replace_part_map), its landmarks
  // kept when they are what is asked, turned to the caller's direction, outliers and confidence
  // assessed. Called on the matcher that made `pair`.
  MatchResult finish(RunPair&& pair, GeodesicRows* final_target_rows) const;
  // Every stage in this matcher's space, before the result is turned to the caller's direction.
  Result<MatchResult> run_in_space(const MatchContext& run, GeodesicRows& rows, bool keep_rows) const;
  // How far a part's final map (target rows in match order) leaves the part's distance bounds:
  // the mean DistanceBounds::residual over ordered pairs of samples; infinity without rows. O(N^2).
  double part_distortion(const GeodesicRows& rows) const;
  // Each match's target vertex and d_iso, and the map's D_iso, from the final rows (row i:
  // match i's image). O(N^2).
  void set_final_map(const GeodesicRows& rows, MatchResult& result) const;
  // A part's final map placed again by its distance bounds (part_replacement.h): its matches'
  // targets and d_iso and its D_iso; its rigidity, orientation and coverage stay those of the
  // map before. Nothing for a complete pair, landmarks, or without the final rows. Sets
  // result.partial.replaced_matches.
  void replace_part_map(GeodesicRows& rows, MatchResult& result) const;
  // Re-assignment onto candidates then adaptive sampling, `cycles` times, from the target rows
  // of the current map (match order), each adaptive run at most `max_sweeps` sweeps (0: as the
  // options say); returns the final rows and sets the final matches' targets and d_iso. With a
  // coarse target, `rows` are the copy's (rows_on_copy), the stages run on it and the final
  // matches are its vertices' own target vertices, with N target rows computed there.
  Result<GeodesicRows> adaptive(GeodesicRows rows, MatchResult& result, std::uint32_t cycles,
                                std::uint32_t max_sweeps, const MatchContext& run) const;
  // A coarse target's rows at the copy vertices of `target_vertices` (distinct copy vertices,
  // in order). O(N (V_c + E_c) log V_c) on `threads` threads; the rows do not depend on them.
  GeodesicRows rows_on_copy(const std::vector<std::uint32_t>& target_vertices, unsigned threads) const;
  // One run, or restarts from phi's finalists (restarts.h); the kept run completed.
  Result<MatchResult> run_from_starts(const InitialStage& initial, const MatchResult& base, GeodesicRows& rows,
                                      bool keep_rows, const MatchContext& run) const;
  // The rigid twin's run: the GA from each of phi's alternatives (the rigid hypotheses), each
  // GA map's surface fit; phi's chosen alternative and the others in order of that fit are
  // completed, kRigidCompletions in all, and the completed map of the lowest surface fit is
  // kept (the first completed where no fit is known). O(A GA + kRigidCompletions completions)
  // for A alternatives.
  Result<MatchResult> run_rigid_hypotheses(const InitialStage& initial, const MatchResult& base, GeodesicRows& rows,
                                           bool keep_rows, const MatchContext& run) const;
  // Vertex ids of coarse copies replaced by the meshes' own, everywhere in the result.
  void to_original_ids(MatchResult& result) const;
  // local_rigidity of a finished map in this matcher's direction (before to_caller_direction;
  // its vertices the shapes' as given): NaN without shapes or in landmarks mode. O(N^2).
  double map_rigidity(const MatchResult& result) const;
  // surface_fit of a finished part's map, in the same direction and with the same unknowns as
  // map_rigidity; NaN for a complete pair and when a shape was matched on a coarse copy of its
  // mesh (whose normals are not the given mesh's). O(V log V + 100 P I log V) (surface_fit.h).
  double map_surface_fit(const MatchResult& result) const;
  // result.surface_fit, measured by map_surface_fit when not yet known (NaN) and kept there: the
  // runs' comparisons and the confidence ask for the same map's fit. The matches must not have
  // changed since it was measured.
  double surface_fit_of(MatchResult& result) const;
  // When swapped(): the result's sides exchanged back to the caller's source -> target.
  void to_caller_direction(MatchResult& result) const;
  // The result's phi fields set to initial's chosen alternative.
  void select_alternative(const InitialStage& initial, MatchResult& result) const;

  MatchSpace space_;
  MatchOptions options_;
  MatchContext context_;
  // Stage options resolved once (constructor): the GA's, the re-assignment's, and the sigma of
  // each adaptive-sampling run of a cycle (options.adaptive_stages, then options.locality).
  GaOptions ga_;
  CandidateRefinementOptions candidates_;
  std::vector<double> adaptive_sigmas_;
  bool swapped_ = false;
  bool anchors_ = false;                   // phi's alternatives include anchored hypotheses
  // A part: makes the second matcher (the same match at the part's spacing). run() calls it on
  // the thread the second run goes on, so that its whole's preparation overlaps the first run.
  std::function<Result<Matcher>()> make_variant_;
  bool rigid_phi_ = false;  // phi's alternatives are rigid_hypotheses alone
  // A part: makes the rigid twin (the same two runs from rigid hypotheses of phi). run() runs
  // it after this one's and keeps its result when it fits the surface better and is more
  // nearly rigid.
  std::function<Result<Matcher>()> make_rigid_twin_;
  // A part's whole prepared at the part's spacing for the second run, kept for the rigid twin's
  // second run (the same shape at the same samples) and let go when run() ends; shared by the
  // copies of the preparing closures, guarded so that run() stays callable from several threads
  // (one run letting it go early only makes another prepare it again).
  struct KeptWhole {
    std::mutex mutex;
    std::shared_ptr<const PreparedShape> whole;
  };
  std::shared_ptr<KeptWhole> variant_whole_;
  // The rigid twin's search for rigid motions (rigid_hypotheses.h), made by whichever of its two
  // runs needs it first and shared with the other: it does not depend on the whole's samples.
  struct SharedRigidMotions;
  std::shared_ptr<SharedRigidMotions> rigid_motions_;
  std::shared_ptr<const CoarseTarget> coarse_target_;  // a dense target's copy (coarse_target.h)
  // Landmarks of a part: the full match runs and the extremities' final matches are reported
  // (keep_landmarks), since phi alone is wrong on most parts.
  bool landmarks_of_full_ = false;
  // The full result cut down to the source extremities' matches, in extremity order. O(N k).
  void keep_landmarks(MatchResult& result) const;
  std::shared_ptr<const PreparedShape> whole_;  // the whole re-sampled at the part's spacing
  double resample_seconds_ = 0;  // preparation inside the matcher (counted in the result's total)
  // A part's landmarks: the two shapes prepared again as a full match prepares them (the space
  // points into them), when the landmarks' preparation differs.
  std::array<std::shared_ptr<const PreparedShape>, 2> own_shapes_;
  Partiality caller_partiality_;  // when swapped_: the partiality as the caller's pair has it
};

}  // namespace isocorr
