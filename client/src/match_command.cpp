#include <charconv>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <optional>

#include "commands.h"
#include "match_command.h"
#include "exit_codes.h"
#include "heap_tuning.h"
#include "isocorr/matching/correspondence.h"
#include "isocorr/matching/dense_map.h"
#include "isocorr/evaluation/evaluation.h"
#include "isocorr/matching/matcher.h"
#include "mesh_loading.h"
#include "isocorr/evaluation/result_json.h"
#include "terminal_progress.h"

namespace isocorr::cli {

Result<std::optional<GroundTruth>> ground_truth_for(const MatchArgs& a, std::size_t n_source, std::size_t n_target) {
  if (!a.gt_path.empty()) {
    auto g = read_ground_truth(a.gt_path, n_source, n_target);
    if (!g) return g.error();
    return std::optional<GroundTruth>(std::move(*g));
  }
  if (a.gt_identity) {
    if (n_source != n_target) return invalid_argument("--gt-identity needs meshes with equal vertex counts");
    return std::optional<GroundTruth>(identity_ground_truth(n_source));
  }
  return std::optional<GroundTruth>();
}

Status write_dense(const MatchArgs& a, const MatchResult& result, const std::vector<std::int64_t>& image,
                   double seconds, std::FILE* say) {
  VertexPairs dense;
  for (std::size_t v = 0; v < image.size(); ++v) {
    if (image[v] < 0) continue;
    dense.source.push_back(static_cast<std::uint32_t>(v));
    dense.target.push_back(static_cast<std::uint32_t>(image[v]));
  }
  if (say) {
    std::fprintf(say, "  dense map: %zu of %zu source vertices mapped in %.2fs, written to %s\n", dense.source.size(),
                 image.size(), seconds, a.dense_path.c_str());
  }
  std::vector<std::string> header = {
      "isocorr match --dense " + a.source + " " + a.target,
      "every source vertex of the matched component -> the target vertex whose distances to the " +
          std::to_string(result.samples) + " matched samples are most alike (seed " + std::to_string(result.seed) +
          ")",
      "source_vertex target_vertex (0-based)"};
  return write_pairs(a.dense_path, dense, header);
}

namespace {

void print_summary(const MatchArgs& a, const LoadedPair& meshes, const PreparedShape& s,
                   const PreparedShape& t, const MatchResult& r, const MapEvaluation* ev,
                   const MapEvaluation* ga_ev, const OracleMap* oracle) {
  std::printf("isocorr match: %zu samples  %s (%zu vertices) -> %s (%zu vertices)\n", r.samples,
              a.source.c_str(), meshes.source.n_vertices(), a.target.c_str(), meshes.target.n_vertices());
  for (const auto& w : s.report.warnings) std::printf("  source: %s\n", w.c_str());
  for (const auto& w : t.report.warnings) std::printf("  target: %s\n", w.c_str());
  if (a.landmarks && r.adaptive) {
    std::printf("  landmarks: %zu extremity matches, taken from the full match of a part (its D_iso %.4f)\n",
                r.matches.size(), r.d_iso);
  } else if (a.landmarks) {
    std::printf("  landmarks: %zu extremity matches (initial bijection only; D_iso among them %.4f)\n",
                r.matches.size(), r.d_iso);
  }
  std::printf("  D_iso %.4f", r.d_iso);
  if (r.adaptive) {
    std::printf(" (GA alone %.4f; re-assignment onto candidates moved %u in %u rounds; adaptive sampling moved %u "
                "samples in %u sweeps)",
                r.ga_d_iso, r.candidate_moves, r.candidate_rounds, r.adaptive_moves, r.adaptive_sweeps);
  }
  std::printf("\n  distances compared by %s", r.distance_scale.c_str());
  if (r.distance_scale == "area") std::printf(" (target's divided by %.4f)", r.distance_scale_ratio);
  if (r.partial.part != "none") {
    std::printf("\n  partial: the %s is the part (%.0f%% of the other's area); %zu of the whole's samples uncovered",
                r.partial.part.c_str(), 100.0 * r.partial.area_ratio, r.partial.uncovered_vertices.size());
  }
  std::printf("\n  seed %llu  generations %u (%s)  initial bijection: %zu extremity matches, D_iso %.4f\n",
              static_cast<unsigned long long>(r.seed), r.generations, r.ga_stop.c_str(),
              r.initial_bijection.size(), r.initial_bijection_d_iso);
  if (r.orientation_used) {
    std::printf("  orientation kept by %.0f%% of neighbour triples; initial bijection: alternative %zu of %zu\n",
                100.0 * r.orientation_score, r.chosen_alternative, r.initial_alternatives);
  }
  for (const auto& w : r.warnings) std::printf("  warning: %s\n", w.c_str());
  if (r.restarts.size() > 1) {
    std::printf("  restarts: %zu runs from the initial bijection's finalists; kept run %zu\n", r.restarts.size(),
                r.kept_restart);
  }
  if (r.confidence.reliable) {
    std::printf("  reliable: estimated chance of a right map %.0f%% (score %.2f)\n", 100 * r.confidence.probability,
                r.confidence.score);
  } else {
    std::printf("  NOT RELIABLE (score %.2f): check this map before using it\n", r.confidence.score);
  }
  for (const auto& reason : r.confidence.reasons) std::printf("    - %s\n", reason.c_str());
  if (r.outlier_factor > 0) {
    std::printf("  outliers: %zu of %zu matches have d_iso above %.1fx the mean%s\n", r.outliers, r.matches.size(),
                r.outlier_factor, a.drop_outliers ? "; left out of the pairs file and the evaluation" : "");
  }
  std::printf("  time: load %.2fs  geodesics %.2fs  initial bijection %.2fs  GA %.2fs  adaptive %.2fs  total %.2fs\n",
              r.times.loading, r.times.geodesics, r.times.initial_bijection, r.times.genetic_algorithm,
              r.times.adaptive_sampling, r.times.total);
  if (ev && ev->n_gt_known > 0) {
    std::printf("  ground truth: D_grd %.4f  matches with error > 0.1: %.1f%%  (%zu of %zu with known truth)\n",
                ev->D_grd, 100.0 * ev->frac_err_above_0_1, ev->n_gt_known, ev->n_matches);
  }
  if (ga_ev && oracle) {
    std::printf("  GA alone: D_grd %.4f; best possible map onto the same target samples: D_grd %.4f\n", ga_ev->D_grd,
                oracle->D_grd);
  }
  const std::size_t shown = std::min<std::size_t>(r.matches.size(), 10);
  std::printf("  matches (source vertex -> target vertex, d_iso), first %zu of %zu%s:\n", shown,
              r.matches.size(), a.pairs_path.empty() ? "; --pairs FILE writes all" : "");
  for (std::size_t i = 0; i < shown; ++i) {
    std::printf("    %7u -> %-7u %.4f\n", r.matches[i].source_vertex, r.matches[i].target_vertex, r.matches[i].d_iso);
  }
}

// "none" or comma-separated numbers (sigma of each adaptive-sampling stage); range checks are
// validate_options'.
Result<std::vector<double>> parse_stage_list(const std::string& text) {
  std::vector<double> out;
  if (text == "none") return out;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min(text.find(',', begin), text.size());
    const std::string item = text.substr(begin, end - begin);
    double value = 0;
    const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), value);
    if (item.empty() || ec != std::errc() || ptr != item.data() + item.size()) {
      return invalid_argument("--as-stages: '" + item + "' is not a number (give sigmas like 0,0.3 or 'none')");
    }
    out.push_back(value);
    begin = end + 1;
  }
  return out;
}

}  // namespace

Status apply_match_flags(MatchArgs& a) {
  a.options.adaptive = !a.no_adaptive && !a.landmarks;
  a.options.coarse_target = !a.no_coarse_target;
  a.options.landmarks_only = a.landmarks;
  auto method = geodesic_method_from_name(a.geodesics);
  if (!method) return method.error();
  a.options.geodesics = *method;
  if (!parse_distance_scale(a.scale, a.options.distance_scale)) {
    return invalid_argument("--scale must be area or diameter, got '" + a.scale + "'");
  }
  if (!parse_partial_mode(a.partial, a.options.partial)) {
    return invalid_argument("--partial must be auto, on or off, got '" + a.partial + "'");
  }
  auto stages = parse_stage_list(a.as_stages);
  if (!stages) return stages.error();
  a.options.adaptive_stages = std::move(*stages);
  if (a.drop_outliers && a.options.outlier_factor == 0) a.options.outlier_factor = kDropOutliersFactor;
  return Ok{};
}

namespace {

int run_match(MatchArgs& a) {
  if (a.landmarks && !a.dense_path.empty()) {
    return report_error(invalid_argument("--dense needs the whole map; --landmarks gives only a few matches"));
  }
  if (Status s = apply_match_flags(a); !s) return report_error(s.error());
  if (Status s = validate_options(a.options); !s) return report_error(s.error());
  reserve_huge_page_heap(kMatchHugePageHeapBytes);
  auto meshes = load_pair(a.source, a.target);
  if (!meshes) return report_error(meshes.error());

  auto truth = ground_truth_for(a, meshes->source.n_vertices(), meshes->target.n_vertices());
  if (!truth) return report_error(truth.error());
  std::optional<GroundTruth> gt = std::move(*truth);

  TerminalProgress progress(!a.quiet && stderr_is_terminal());
  const auto preparation_start = std::chrono::steady_clock::now();
  auto prepared = prepare_pair(meshes->source, meshes->target, a.options, &progress);
  // Wall time of both shapes' preparation: the longer one's when they run side by side, their
  // sum on one thread.
  const double preparation_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - preparation_start).count();
  if (!prepared) return report_error(prepared.error());
  auto matcher = Matcher::create(prepared->first, prepared->second, a.options);
  if (!matcher) return report_error(matcher.error());
  if (!a.dense_path.empty()) {
    if (Status s = matcher->dense_supported(); !s) return report_error(s.error());
  }
  // The final target rows, kept only for what reads them: a dense map, or an evaluation on
  // edge-path rows (below).
  GeodesicRows final_rows;
  const bool keep_final_rows = !a.dense_path.empty() || (gt && a.options.geodesics == GeodesicMethod::kDijkstra);
  auto result = matcher->run(&progress, nullptr, keep_final_rows ? &final_rows : nullptr);
  if (!result) return report_error(result.error());
  result->times.add_preparation(meshes->seconds, preparation_seconds);

  // The final rows are of the GA's distances (the heat method's under --geodesics hybrid): so
  // must the source's be. Landmarks of large meshes come from coarse copies, whose rows index
  // other vertices: those are evaluated on the meshes themselves.
  const MatchSpace& space = matcher->space();
  // Coarse copies (landmarks of large meshes) and a match run from the target (the part) onto
  // the source have no source sample rows for the matches: those are evaluated from scratch.
  const bool no_sample_rows = space.coarse() || matcher->swapped();
  const GeodesicRows& sample_rows = space.ga_source_rows();
  // The yardstick is edge-path distances on the meshes themselves (as ../shared/evaluator):
  // the rows at hand serve only when they are edge paths of these very vertices.
  const bool evaluate_from_scratch = a.options.geodesics != GeodesicMethod::kDijkstra || no_sample_rows;
  VertexPairs pairs;
  // Rows of the kept matches, in the same order as `pairs`: only to evaluate with (N full rows
  // a side, 80 MB each on a 200K-vertex mesh).
  GeodesicRows source_rows(prepared->first.rows.n_vertices()), target_rows(final_rows.n_vertices());
  for (std::size_t i = 0; i < result->matches.size(); ++i) {
    const Match& m = result->matches[i];
    if (a.drop_outliers && m.outlier) continue;
    pairs.source.push_back(m.source_vertex);
    pairs.target.push_back(m.target_vertex);
    if (!gt || evaluate_from_scratch) continue;
    const auto sr = sample_rows.row(m.sample);
    std::copy(sr.begin(), sr.end(), source_rows.append(sample_rows.source(m.sample)).begin());
    const auto tr = final_rows.row(i);
    std::copy(tr.begin(), tr.end(), target_rows.append(final_rows.source(i)).begin());
  }
  std::optional<MapEvaluation> ev, ga_ev;
  std::optional<OracleMap> oracle;
  if (gt && evaluate_from_scratch) {
    // What the preparation already holds is not computed again: each mesh's edge graph (when
    // the shape was prepared on the mesh itself, not a coarse copy) and, when the source's
    // sample rows are edge paths (hybrid prepares them so) and the matches are the source's
    // samples in order, their rows (N rows fewer).
    EdgePathsAtHand source_at_hand, target_at_hand;
    if (prepared->first.original_vertex.empty()) source_at_hand.graph = &prepared->first.graph;
    if (prepared->second.original_vertex.empty()) target_at_hand.graph = &prepared->second.graph;
    const GeodesicRows& edge_rows = prepared->first.rows;
    bool rows_in_order = !no_sample_rows && prepared->first.solver.method() == GeodesicMethod::kDijkstra &&
                         edge_rows.n_rows() == pairs.source.size();
    for (std::size_t k = 0; rows_in_order && k < pairs.source.size(); ++k) {
      rows_in_order = edge_rows.source(k) == pairs.source[k];
    }
    if (rows_in_order) source_at_hand.rows = &edge_rows;
    auto e = evaluate_map_on_meshes(meshes->source, meshes->target, pairs, &*gt, a.options.threads, source_at_hand,
                                    target_at_hand);
    if (!e) return report_error(e.error());
    ev = std::move(*e);
  } else if (gt) {
    ev = evaluate_map(pairs, source_rows, prepared->first.diameter, target_rows, prepared->second.diameter, &*gt);
  }
  if (gt && a.options.geodesics != GeodesicMethod::kHeat && !a.landmarks) {
    // The samples' own rows are edge paths (also under hybrid).
    if (result->ga_target_samples.size() == result->matches.size()) {
      // The GA's own map (before adaptive sampling) and the best any map onto the same target
      // samples could do: how far the GA is from its optimum.
      VertexPairs ga_pairs;
      GeodesicRows ga_rows(prepared->second.rows.n_vertices());
      for (std::size_t i = 0; i < result->matches.size(); ++i) {
        const std::uint32_t j = result->ga_target_samples[i];
        ga_pairs.source.push_back(result->matches[i].source_vertex);
        ga_pairs.target.push_back(prepared->second.rows.source(j));
        const auto row = prepared->second.rows.row(j);
        std::copy(row.begin(), row.end(), ga_rows.append(prepared->second.rows.source(j)).begin());
      }
      ga_ev = evaluate_map(ga_pairs, prepared->first.rows, prepared->first.diameter, ga_rows,
                           prepared->second.diameter, &*gt);
      oracle = best_bijection_onto_samples(prepared->first.samples.vertices(), prepared->second.rows,
                                           prepared->second.diameter, *gt);
    }
  }
  print_summary(a, *meshes, prepared->first, prepared->second, *result, ev ? &*ev : nullptr,
                ga_ev ? &*ga_ev : nullptr, oracle ? &*oracle : nullptr);

  if (!a.pairs_path.empty()) {
    std::vector<std::string> header = {
        "isocorr match " + a.source + " " + a.target,
        "samples " + std::to_string(result->samples) + " seed " + std::to_string(result->seed) +
            " adaptive " + (result->adaptive ? "on" : "off") + " D_iso " + std::to_string(result->d_iso),
        "source_vertex target_vertex (0-based)"};
    if (a.drop_outliers) {
      header.insert(header.begin() + 2, std::to_string(result->outliers) + " outlier matches left out (d_iso > " +
                                            std::to_string(result->outlier_factor) + " x mean)");
    }
    if (Status s = write_pairs(a.pairs_path, pairs, header); !s) return report_error(s.error());
  }
  if (!a.dense_path.empty()) {
    const auto t = std::chrono::steady_clock::now();
    auto image = dense_map_of_match(space, *result, final_rows, a.drop_outliers, {.threads = a.options.threads});
    if (!image) return report_error(image.error());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    if (Status s = write_dense(a, *result, *image, seconds, stdout); !s) return report_error(s.error());
  }
  if (!a.json_path.empty()) {
    nlohmann::json j = to_json(*result);
    j["source"]["path"] = a.source;
    j["target"]["path"] = a.target;
    if (ev) {
      j["evaluation"] = to_json(*ev, false);
      j["evaluation"]["ground_truth"] = gt->description;
      if (ga_ev && oracle) {
        j["evaluation"]["ga_D_grd"] = ga_ev->D_grd;
        j["evaluation"]["oracle_D_grd"] = oracle->D_grd;
      }
    }
    if (Status s = write_json_file(a.json_path, j); !s) return report_error(s.error());
  }
  return kExitOk;
}

}  // namespace

Runner add_match_command(CLI::App& app, RemoteMatch remote) {
  auto args = std::make_shared<MatchArgs>();
  CLI::App* cmd = app.add_subcommand("match", "Match two meshes in-process and print a summary");
  cmd->add_option("source", args->source, "Source mesh (OFF, OBJ, PLY or STL)")->required();
  cmd->add_option("target", args->target, "Target mesh")->required();
  cmd->add_option("--samples,-n", args->options.samples, "Samples per shape (N)")->capture_default_str();
  cmd->add_flag("--landmarks", args->landmarks,
                "Only the flip-resolved extremity matches (initial bijection), fast: for scan registration");
  cmd->add_option("--seed", args->options.seed, "Seed of every random choice")->capture_default_str();
  cmd->add_flag("--no-adaptive", args->no_adaptive, "Skip adaptive sampling (GA only)");
  cmd->add_option("--pairs", args->pairs_path, "Write 'source_vertex target_vertex' lines here");
  cmd->add_option("--json", args->json_path, "Write the whole result as JSON here");
  cmd->add_option("--gt", args->gt_path, "Ground truth (line k: target id of source vertex k, -1 unknown); adds D_grd");
  cmd->add_flag("--gt-identity", args->gt_identity, "Ground truth is identity on vertex ids; adds D_grd");
  cmd->add_option("--threads", args->options.threads, "Worker threads (0: one per core); results do not depend on it");
  cmd->add_option("--max-generations", args->options.ga.max_generations, max_generations_help())
      ->capture_default_str();
  cmd->add_option("--geodesics", args->geodesics,
                  "Distances for sampling, fitness and adaptive sampling: dijkstra (edge paths, the paper), "
                  "heat (heat method), or hybrid (edge paths choose samples and phi, the heat method drives GA and "
                  "adaptive sampling on sliver-free meshes); evaluation always uses edge paths")
      ->check(CLI::IsMember({"dijkstra", "heat", "hybrid"}))
      ->capture_default_str();
  cmd->add_option("--scale", args->scale,
                  "How the shapes' distances are compared: area (the target's rescaled to the same surface area; "
                  "falls back to diameter when the areas differ by more than 1.25x) or diameter (each shape by its "
                  "own maximum geodesic distance, the paper)")
      ->check(CLI::IsMember({"area", "diameter"}))
      ->capture_default_str();
  cmd->add_option("--partial", args->partial,
                  "Partial matching, when one shape is part of the other (a range view, a cut, a scan with holes): "
                  "auto (when exactly one shape has a long boundary), on, or off")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
  cmd->add_option("--restarts", args->options.restarts,
                  "When the choice of the initial bijection is ambiguous, run the GA from this many starts (its "
                  "finalists, then new seeds) and keep the best by the objective (1: one run)")
      ->capture_default_str();
  cmd->add_option("--restart-sweeps", args->options.restart_sweeps,
                  "Adaptive-sampling sweeps each restart is ranked after (0: ranked on the GA's map)")
      ->capture_default_str();
  cmd->add_flag("--restart-always", args->options.restart_always, "Restart every pair, not only ambiguous ones");
  cmd->add_option("--as-radius", args->options.adaptive_sampling.search_radius,
                  "Adaptive sampling search radius (normalised; 0 = one-ring as in the paper)")
      ->capture_default_str();
  cmd->add_option("--as-alpha", args->options.adaptive_sampling.alpha,
                  "Adaptive sampling: weight of the even-spacing (radius) term of Eq. 5")
      ->capture_default_str();
  cmd->add_option("--as-min-gain", args->options.adaptive_sampling.min_gain,
                  "Adaptive sampling: smallest energy gain worth a move (each costs a Dijkstra run)")
      ->capture_default_str();
  cmd->add_option("--locality", args->options.locality,
                  "sigma of the weights that trust near sample pairs more (normalised; 0: all alike, the paper)")
      ->capture_default_str();
  cmd->add_option("--as-stages", args->as_stages,
                  "Adaptive sampling stages before the final one (--locality): a comma-separated sigma each "
                  "(0: all pairs alike), or 'none'")
      ->capture_default_str();
  cmd->add_option("--candidates", args->options.candidate_factor,
                  "Before adaptive sampling, re-assign all matches at once onto about this many x N evenly spread "
                  "target vertices (0: off)")
      ->capture_default_str();
  cmd->add_option("--candidate-rounds", args->options.candidate_rounds,
                  "Assignment rounds of that re-assignment at most")
      ->capture_default_str();
  cmd->add_flag("--no-coarse-target", args->no_coarse_target,
                "Run re-assignment and adaptive sampling on the target itself even when it is at least twice as "
                "dense as the source (by default they run on a copy at the source's density)");
  cmd->add_option("--cycles", args->options.adaptive_cycles,
                  "Re-assignment onto candidates then adaptive sampling, this many times (1-10)")
      ->capture_default_str();
  cmd->add_option("--alternatives", args->options.initial.max_alternatives,
                  "Initial bijections (near the small GA's best) whose maps are scored before one is chosen")
      ->capture_default_str();
  cmd->add_option("--screening-sweeps", args->options.selection.screening_sweeps,
                  "Adaptive-sampling sweeps that screen each finalist initial bijection (0: off)")
      ->capture_default_str();
  cmd->add_option("--ambiguous-screening-sweeps", args->options.selection.ambiguous_screening_sweeps,
                  "When screening is off and the finalists' scores are within 2%, screen them with this many "
                  "sweeps after all (0: never)")
      ->capture_default_str();
  cmd->add_option("--area-weight", args->options.selection.area_weight,
                  "Weight of the disk-area profile mismatch when choosing among finalists")
      ->capture_default_str();
  cmd->add_option("--dense", args->dense_path,
                  "Also write a dense map: every source vertex -> a target vertex (same pairs format)");
  cmd->add_option("--outlier-factor", args->options.outlier_factor,
                  "Mark matches with d_iso above this x the mean as outliers (0: none; JSON shows them)");
  cmd->add_flag("--drop-outliers", args->drop_outliers,
                "Leave outliers (default factor 3, as the author's code) out of --pairs and the evaluation");
  cmd->add_flag("--quiet,-q", args->quiet, "No progress line on stderr");
  cmd->add_flag("--events", args->events,
                "With --server: one JSON object per job event per line on stdout, flushed as it arrives, the last "
                "line the result (instead of the summary)");
  return [args, &app, cmd, remote] {
    const auto* server = app.get_option_no_throw("--server");
    if (server && server->count() > 0) {
      // Tuning the service does not take per job: refused rather than silently ignored.
      for (const char* name : {"--locality", "--alternatives", "--as-radius", "--as-alpha", "--as-min-gain",
                               "--as-stages", "--candidates", "--candidate-rounds", "--cycles", "--screening-sweeps",
                               "--ambiguous-screening-sweeps", "--area-weight", "--restart-sweeps",
                               "--restart-always", "--no-coarse-target"}) {
        if (cmd->count(name) > 0) {
          return report_error(invalid_argument(std::string(name) +
                                               " is not available with --server (the service uses its defaults)"));
        }
      }
      if (!remote) {
        return report_error(Error{ErrorCode::kInternal, "match --server runs in isocorr-remote, not in this binary"});
      }
      return remote(*args, app);
    }
    if (args->events) {
      return report_error(invalid_argument("--events streams a server job's events: give --server HOST:PORT"));
    }
    return run_match(*args);
  };
}

}  // namespace isocorr::cli
