// Scans against one cached template through a daemon: the per-scan cost, measured (never
// asserted), and what the cache saves against a local match of the same pair.
//   isocorr_bench_template (--server HOST:PORT | --isocorrd BINARY) [--template MESH] [SCAN ...]
//       [--data DIR] [--samples N] [--seed S] [--local ISOCORR] [--token T] [--csv FILE]
//
// 1. The template is uploaded once, then a warm-up job (template onto itself, one GA generation,
//    no adaptive sampling) prepares it: its loading and geodesics, as the daemon reports them, are
//    what every later job with it skips (the prepared-shape cache keys by mesh, N and geodesics).
// 2. Each scan, one after another, as a pipeline sends them: upload it, submit the job (source:
//    the scan, target: the template, by mesh id; the match runs from the part), watch it to the
//    end. Per scan: upload, queue, the server's phase times, end to end at the client.
// 3. With --local, each scan's daemon job is followed by `ISOCORR match SCAN TEMPLATE` as a child
//    process (same N and seed; its wall time around the process, its --json times), so both see
//    the same machine state. "saved" is the local wall time minus the daemon's end-to-end time;
//    "same" says whether both gave the same pairs (same seed and input: they must).
//
// Without scans it runs the 20 human scans of the dev sets under --data (views, cuts, holes, the
// 95K FAUST and the 200K SCAPE scan) against --template (default DATA/scape/mesh000.off).
// Figures vary with the machine's load: on a shared machine compare the columns of one run.
#include <CLI/CLI.hpp>
#include <grpcpp/grpcpp.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "bench_util.h"
#include "isocorr/v1/correspondence.grpc.pb.h"

namespace {

namespace v1 = ::isocorr::v1;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The dev sets' human scans, relative to --data: SCAPE views, cuts and holes, the 200K SCAPE
// scan, FAUST views, cuts and holes, the 95K FAUST scan.
const char* const kDevScans[] = {
    "partial/scape001_backview.off",     "partial/scape003_holes.off",
    "partial/scape002_scan.off",         "partial_wide/scape003_viewscan.off",
    "partial_wide/scape004_view_px.off", "partial_wide/scape005_cut_x50.off",
    "partial_wide/scape006_view_nx.off", "partial_wide/scape007_cut_y65.off",
    "partial_wide/scape008_view_pz.off", "partial_wide/scape009_holes30.off",
    "partial/faust000_scan.off",         "partial/faust010_frontview.off",
    "partial_wide/faust020_view_px.off", "partial_wide/faust022_cut_z55.off",
    "partial_wide/faust030_viewscan.off", "partial_wide/faust031_view_nz.off",
    "partial_wide/faust032_cut_x60.off", "partial_wide/faust040_holes20.off",
    "partial_wide/faust041_view_py.off", "partial_wide/faust012_cut_y40.off",
};

std::optional<v1::MeshFormat> format_of(const fs::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".off") return v1::MESH_FORMAT_OFF;
  if (ext == ".obj") return v1::MESH_FORMAT_OBJ;
  if (ext == ".ply") return v1::MESH_FORMAT_PLY;
  if (ext == ".stl") return v1::MESH_FORMAT_STL;
  return std::nullopt;
}

struct Client {
  std::unique_ptr<v1::Correspondence::Stub> stub;
  std::string token;

  void authorize(grpc::ClientContext& ctx) const {
    if (!token.empty()) ctx.AddMetadata("authorization", "Bearer " + token);
  }

  // Streams the file in 1 MiB chunks, as `isocorr upload` does; the error message on failure.
  std::optional<v1::MeshRef> upload(const fs::path& path, std::string* error) const {
    const auto format = format_of(path);
    std::ifstream in(path, std::ios::binary);
    if (!format || !in) {
      *error = "cannot read " + path.string() + (format ? "" : " (format from its extension: off, obj, ply, stl)");
      return std::nullopt;
    }
    std::ostringstream s;
    s << in.rdbuf();
    const std::string bytes = s.str();
    grpc::ClientContext ctx;
    authorize(ctx);
    v1::MeshRef ref;
    auto writer = stub->UploadMesh(&ctx, &ref);
    v1::UploadMeshRequest part;
    part.mutable_header()->set_format(*format);
    part.mutable_header()->set_size_bytes(bytes.size());
    part.mutable_header()->set_name(path.filename().string());
    bool ok = writer->Write(part);
    constexpr std::size_t kChunk = 1 << 20;
    for (std::size_t at = 0; ok && at < bytes.size(); at += kChunk) {
      part.set_chunk(bytes.substr(at, kChunk));
      ok = writer->Write(part);
    }
    writer->WritesDone();
    const grpc::Status status = writer->Finish();
    if (!status.ok()) {
      *error = "upload of " + path.string() + ": " + status.error_message();
      return std::nullopt;
    }
    return ref;
  }

  // Submits and watches to the end; the final job, or the error message.
  std::optional<v1::Job> run(const v1::SubmitJobRequest& request, std::string* error) const {
    grpc::ClientContext ctx;
    authorize(ctx);
    auto reader = stub->SubmitAndWatch(&ctx, request);
    v1::JobEvent e;
    std::optional<v1::Job> last;
    while (reader->Read(&e)) {
      if (e.has_finished()) last = e.finished();
    }
    const grpc::Status status = reader->Finish();
    if (!status.ok() || !last) {
      *error = "job: " + (status.ok() ? std::string("no final event") : status.error_message());
      return std::nullopt;
    }
    if (last->state() != v1::JOB_STATE_SUCCEEDED) {
      *error = "job " + last->job_id() + " ended " + v1::JobState_Name(last->state()) + ": " + last->error().message();
      return std::nullopt;
    }
    return last;
  }
};

struct LocalRun {
  double wall = 0, total = 0, loading = 0, geodesics = 0;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
};

// `isocorr match SCAN TEMPLATE -n N --seed S --quiet --json FILE` as a child; nullopt if it failed.
std::optional<LocalRun> run_local(const std::string& binary, const fs::path& scan, const fs::path& templ,
                                  unsigned samples, unsigned long long seed, const fs::path& json_path) {
  std::vector<std::string> args = {binary,        "match", scan.string(), templ.string(),   "-n", std::to_string(samples),
                                   "--seed",      std::to_string(seed), "--quiet", "--json", json_path.string()};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const auto t = Clock::now();
  pid_t pid = 0;
  posix_spawn_file_actions_t actions;  // its summary and pairs on stdout would drown the table
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  const bool spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) == 0;
  posix_spawn_file_actions_destroy(&actions);
  if (!spawned) return std::nullopt;
  int status = 0;
  waitpid(pid, &status, 0);
  LocalRun run;
  run.wall = seconds_since(t);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return std::nullopt;
  std::ifstream in(json_path);
  const auto j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded()) return std::nullopt;
  run.total = j["times"]["total"].get<double>();
  run.loading = j["times"]["loading"].get<double>();
  run.geodesics = j["times"]["geodesics"].get<double>();
  for (const auto& m : j["matches"]) run.pairs.emplace_back(m["source_vertex"].get<std::uint32_t>(), m["target_vertex"].get<std::uint32_t>());
  return run;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"isocorr: scans against one cached template through a daemon"};
  std::string server, daemon_binary, template_path, data = "../shared/data", local_binary, token, csv_path;
  std::vector<std::string> scans;
  unsigned samples = 100;
  unsigned long long seed = 1;
  auto* server_opt = app.add_option("--server", server, "A running isocorrd (HOST:PORT)");
  app.add_option("--isocorrd", daemon_binary, "Or start this isocorrd binary on a free port for the run")
      ->excludes(server_opt);
  app.add_option("--template", template_path, "The template (default: DATA/scape/mesh000.off)");
  app.add_option("scans", scans, "Scans (default: the 20 human scans of the dev sets under --data)");
  app.add_option("--data", data, "The benchmark data")->capture_default_str();
  app.add_option("--samples,-n", samples, "N")->capture_default_str();
  app.add_option("--seed", seed, "Seed of every job")->capture_default_str();
  app.add_option("--local", local_binary, "An isocorr binary: also run each pair locally, after its daemon job");
  app.add_option("--token", token, "Token for a server that requires one");
  app.add_option("--csv", csv_path, "Also write one line per scan here");
  CLI11_PARSE(app, argc, argv);
  if (server.empty() == daemon_binary.empty()) {
    std::fprintf(stderr, "template_bench: give --server HOST:PORT or --isocorrd BINARY\n");
    return 2;
  }
  if (template_path.empty()) template_path = (fs::path(data) / "scape" / "mesh000.off").string();
  if (scans.empty()) {
    for (const char* s : kDevScans) scans.push_back((fs::path(data) / s).string());
  }

  const fs::path dir = fs::temp_directory_path() / ("isocorr_template_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  pid_t daemon_pid = 0;
  if (!daemon_binary.empty()) {
    const auto spawned = isocorr::bench::spawn_daemon(daemon_binary, dir, {});
    daemon_pid = spawned.pid;
    if (spawned.port == 0) {
      std::fprintf(stderr, "template_bench: %s did not start (see %s)\n", daemon_binary.c_str(),
                   (dir / "daemon.log").c_str());
      return 1;
    }
    server = "127.0.0.1:" + std::to_string(spawned.port);
  }
  const auto stop_daemon = [&] {
    if (daemon_pid == 0) return;
    kill(daemon_pid, SIGTERM);
    int status = 0;
    waitpid(daemon_pid, &status, 0);
    daemon_pid = 0;
  };
  grpc::ChannelArguments channel_args;
  channel_args.SetMaxReceiveMessageSize(64 << 20);
  Client client{v1::Correspondence::NewStub(
                    grpc::CreateCustomChannel(server, grpc::InsecureChannelCredentials(), channel_args)),
                token};
  const auto fail = [&](const std::string& message) {
    std::fprintf(stderr, "template_bench: %s\n", message.c_str());
    stop_daemon();
    fs::remove_all(dir);
    return 1;
  };

  std::string error;
  auto t = Clock::now();
  const auto templ = client.upload(template_path, &error);
  if (!templ) return fail(error);
  const double template_upload = seconds_since(t);
  v1::SubmitJobRequest warm;
  warm.mutable_source()->set_mesh_id(templ->mesh_id());
  warm.mutable_target()->set_mesh_id(templ->mesh_id());
  warm.mutable_options()->set_samples(samples);
  warm.mutable_options()->set_seed(seed);
  warm.mutable_options()->set_max_generations(1);
  warm.mutable_options()->set_adaptive_sampling(false);
  warm.mutable_options()->set_restarts(1);
  t = Clock::now();
  const auto warmed = client.run(warm, &error);
  if (!warmed) return fail("warm-up " + error);
  const double warm_wall = seconds_since(t);
  const auto& wt = warmed->result().times();
  std::printf("template %s (%u vertices) on %s, N %u, seed %llu\n", template_path.c_str(), templ->vertices(),
              server.c_str(), samples, seed);
  // Both sides miss the cache in the warm-up, so the daemon loads and prepares the template once
  // per side (job_execution.cpp): half of each is what one side costs a job without the cache.
  std::printf("  upload %.2f s; warm-up job (template onto itself, uncached) %.2f s: loading %.2f s and geodesics "
              "%.2f s for its two sides, so the template costs an uncached job %.2f s\n\n",
              template_upload, warm_wall, wt.loading(), wt.geodesics(), (wt.loading() + wt.geodesics()) / 2);

  std::printf("%-34s %7s | %6s %5s %6s %6s %6s %6s %6s %6s %6s | %6s", "scan", "verts", "upload", "queue", "load", "geod",
              "phi", "GA", "AS", "rest", "total", "e2e");
  if (!local_binary.empty()) std::printf(" | %6s %6s %6s %6s %4s", "local", "l.tot", "l.geod", "saved", "same");
  std::printf("\n");
  std::FILE* csv = csv_path.empty() ? nullptr : std::fopen(csv_path.c_str(), "w");
  if (csv) {
    std::fprintf(csv, "scan,vertices,upload,queue,loading,geodesics,initial_bijection,genetic_algorithm,"
                      "adaptive_sampling,total,end_to_end,geodesics_cached,local_wall,local_total,local_geodesics,same\n");
  }
  std::vector<double> e2e, server_total, local_wall, saved;
  // Loading and geodesics per scan: the daemon's (with the upload, the scan's parse) against the
  // local run's (both meshes, prepared in parallel). The stages after them do the same work on
  // both (the same pairs), so this difference is what the cache saves whatever the load; the
  // difference of wall times adds the load's noise to it.
  double local_preparation = 0, daemon_preparation = 0, local_sum = 0;
  unsigned same_count = 0, compared = 0;
  for (const std::string& scan : scans) {
    const auto t0 = Clock::now();
    const auto ref = client.upload(scan, &error);
    if (!ref) return fail(error);
    const double upload = seconds_since(t0);
    v1::SubmitJobRequest r;
    r.mutable_source()->set_mesh_id(ref->mesh_id());
    r.mutable_target()->set_mesh_id(templ->mesh_id());
    r.mutable_options()->set_samples(samples);
    r.mutable_options()->set_seed(seed);
    const auto job = client.run(r, &error);
    if (!job) return fail(scan + ": " + error);
    const double end_to_end = seconds_since(t0);
    const auto& tm = job->result().times();
    const double queue = job->started_unix() - job->submitted_unix();
    e2e.push_back(end_to_end);
    server_total.push_back(tm.total());
    const std::string name = fs::path(scan).parent_path().filename().string() + "/" + fs::path(scan).stem().string();
    // What no phase holds: a part's other run and its whole sampled again at the part's spacing
    // (matcher.h; each under its own N in the cache), which the kept run's phases leave out.
    const double rest = tm.total() - tm.loading() - tm.geodesics() - tm.initial_bijection() - tm.genetic_algorithm() -
                        tm.adaptive_sampling();
    std::printf("%-34s %7u | %6.2f %5.2f %6.2f %6.2f %6.2f %6.2f %6.2f %6.2f %6.2f | %6.2f", name.c_str(),
                ref->vertices(), upload, queue, tm.loading(), tm.geodesics(), tm.initial_bijection(),
                tm.genetic_algorithm(), tm.adaptive_sampling(), rest, tm.total(), end_to_end);
    std::optional<LocalRun> local;
    bool same = false;
    if (!local_binary.empty()) {
      local = run_local(local_binary, scan, template_path, samples, seed, dir / "local.json");
      if (!local) return fail(scan + ": the local match failed");
      std::vector<std::pair<std::uint32_t, std::uint32_t>> remote;
      for (const auto& m : job->result().matches()) remote.emplace_back(m.source_vertex(), m.target_vertex());
      same = remote == local->pairs;
      ++compared;
      same_count += same ? 1 : 0;
      local_wall.push_back(local->wall);
      saved.push_back(local->wall - end_to_end);
      local_preparation += local->loading + local->geodesics;
      daemon_preparation += upload + tm.loading() + tm.geodesics();
      local_sum += local->total;
      std::printf(" | %6.2f %6.2f %6.2f %6.2f %4s", local->wall, local->total, local->loading + local->geodesics,
                  local->wall - end_to_end, same ? "yes" : "NO");
    }
    std::printf("\n");
    std::fflush(stdout);
    if (csv) {
      std::fprintf(csv, "%s,%u,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,", name.c_str(), ref->vertices(), upload,
                   queue, tm.loading(), tm.geodesics(), tm.initial_bijection(), tm.genetic_algorithm(),
                   tm.adaptive_sampling(), tm.total(), end_to_end, tm.geodesics_cached() ? 1 : 0);
      if (local) {
        std::fprintf(csv, "%.4f,%.4f,%.4f,%d\n", local->wall, local->total, local->loading + local->geodesics, same ? 1 : 0);
      } else {
        std::fprintf(csv, ",,,\n");
      }
    }
  }
  if (csv) std::fclose(csv);
  const auto sum = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s;
  };
  using isocorr::bench::percentile;
  std::printf("\n%zu scans: end to end per scan median %.2f s (mean %.2f, max %.2f); on the server median %.2f s\n",
              e2e.size(), percentile(e2e, 0.5), sum(e2e) / static_cast<double>(e2e.size()), percentile(e2e, 1.0),
              percentile(server_total, 0.5));
  if (!local_wall.empty()) {
    std::printf("local matches: median %.2f s (mean %.2f); the daemon with the cached template saves %.2f s a scan "
                "(median), %.0f%% of the local time in all; %u of %u with the same pairs\n",
                percentile(local_wall, 0.5), sum(local_wall) / static_cast<double>(local_wall.size()),
                percentile(saved, 0.5), 100.0 * sum(saved) / sum(local_wall), same_count, compared);
    const double n = static_cast<double>(local_wall.size());
    std::printf("loading and geodesics a scan: local %.2f s, daemon %.2f s with the upload: the cached template saves "
                "%.2f s a scan, %.1f%% of a local match's time (%.2f s on average)\n",
                local_preparation / n, daemon_preparation / n, (local_preparation - daemon_preparation) / n,
                100.0 * (local_preparation - daemon_preparation) / local_sum, local_sum / n);
  }
  stop_daemon();
  fs::remove_all(dir);
  return 0;
}
