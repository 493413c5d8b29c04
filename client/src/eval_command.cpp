#include <iostream>
#include <optional>

#include "commands.h"
#include "exit_codes.h"
#include "isocorr/evaluation/evaluation.h"
#include "mesh_loading.h"
#include "isocorr/evaluation/result_json.h"

namespace isocorr::cli {
namespace {

struct EvalArgs {
  std::string source, target, pairs, gt_path;
  bool no_gt = false, per_match = false;
};

int run_eval(const EvalArgs& a) {
  auto meshes = load_pair(a.source, a.target);
  if (!meshes) return report_error(meshes.error());
  auto pairs = read_pairs(a.pairs);
  if (!pairs) return report_error(pairs.error());
  std::optional<GroundTruth> gt;
  if (!a.gt_path.empty()) {
    auto g = read_ground_truth(a.gt_path, meshes->source.n_vertices(), meshes->target.n_vertices());
    if (!g) return report_error(g.error());
    gt = std::move(*g);
  } else if (!a.no_gt && meshes->source.n_vertices() == meshes->target.n_vertices()) {
    gt = identity_ground_truth(meshes->source.n_vertices());
  }
  auto ev = evaluate_map_on_meshes(meshes->source, meshes->target, *pairs, gt ? &*gt : nullptr);
  if (!ev) return report_error(ev.error());
  auto j = to_json(*ev, a.per_match);
  j["ground_truth"] = gt ? gt->description : "none";
  std::cout << j.dump() << '\n';
  return kExitOk;
}

}  // namespace

Runner add_eval_command(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand("eval", "Evaluate a pairs file: D_iso, D_grd, error fractions (JSON)");
  cmd->add_option("source", args->source, "Source mesh")->required();
  cmd->add_option("target", args->target, "Target mesh")->required();
  cmd->add_option("pairs", args->pairs, "Pairs file ('source_vertex target_vertex' lines)")->required();
  auto* gt = cmd->add_option("--gt", args->gt_path,
                             "Ground truth file (line k: target id of source vertex k, -1 unknown); "
                             "default: identity when the vertex counts agree");
  cmd->add_flag("--no-gt", args->no_gt, "No ground truth (D_grd null)")->excludes(gt);
  cmd->add_flag("--per-match", args->per_match, "Also print per-match d_iso and errors");
  return [args] { return run_eval(*args); };
}

}  // namespace isocorr::cli
