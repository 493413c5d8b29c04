#include <fstream>
#include <iostream>

#include "commands.h"
#include "exit_codes.h"
#include "isocorr/mesh/mesh_io.h"
#include "isocorr/mesh/procedural_shapes.h"

namespace isocorr::cli {
namespace {

struct GenerateArgs {
  std::string shape = "creature", out, gt_out;
  double pose = 0;
  unsigned level = 4;
  long long permute_seed = -1;
  bool binary = false;
};

int run_generate(const GenerateArgs& a) {
  TriangleMesh mesh;
  if (a.shape == "creature") {
    mesh = make_creature({.subdivisions = a.level, .pose = a.pose});
  } else if (a.shape == "sphere") {
    mesh = icosphere(a.level);
  } else if (a.shape == "torus") {
    mesh = torus(1.0, 0.35, 16u << (a.level / 2), 6u << (a.level / 2));
  } else {
    return report_error(invalid_argument("unknown shape '" + a.shape + "' (creature, sphere, torus)"));
  }
  std::vector<std::uint32_t> new_id;
  if (a.permute_seed >= 0) {
    auto p = permute_vertices(mesh, static_cast<std::uint64_t>(a.permute_seed));
    mesh = std::move(p.mesh);
    new_id = std::move(p.new_id);
  }
  if (Status s = write_mesh(mesh, a.out, a.binary); !s) return report_error(s.error());
  if (!a.gt_out.empty()) {
    // Ground truth from the unpermuted shape (ids 0..V-1) to this one.
    std::ofstream gt(a.gt_out);
    for (std::size_t v = 0; v < mesh.n_vertices(); ++v) gt << (new_id.empty() ? v : new_id[v]) << '\n';
    gt.close();
    if (!gt) return report_error(Error{ErrorCode::kIo, a.gt_out + ": cannot write"});
  }
  std::cerr << "isocorr generate: wrote " << a.out << " (" << mesh.n_vertices() << " vertices, "
            << mesh.n_faces() << " faces)\n";
  return kExitOk;
}

}  // namespace

Runner add_generate_command(CLI::App& app) {
  auto args = std::make_shared<GenerateArgs>();
  CLI::App* cmd = app.add_subcommand("generate", "Write a procedural test shape (exact ground truth)");
  cmd->add_option("shape", args->shape, "creature, sphere or torus")->required();
  cmd->add_option("out", args->out, "Output mesh file (.off, .obj, .ply, .stl)")->required();
  cmd->add_option("--pose", args->pose, "Creature pose: 0 rest, 1 bent limbs")->capture_default_str();
  cmd->add_option("--level", args->level, "Resolution: icosphere subdivisions (4: 2562 vertices)")
      ->check(CLI::Range(0u, 7u))->capture_default_str();
  cmd->add_option("--permute", args->permute_seed, "Shuffle vertex ids with this seed");
  cmd->add_option("--gt-out", args->gt_out, "Write ground truth from the unshuffled ids (one id a line)");
  cmd->add_flag("--binary", args->binary, "Binary PLY/STL");
  return [args] { return run_generate(*args); };
}

}  // namespace isocorr::cli
