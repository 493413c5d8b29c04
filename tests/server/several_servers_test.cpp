// Three daemons on loopback and one client given all their addresses: new jobs are spread over
// the servers by gRPC's round_robin, and every call about a job reaches the server whose id
// the job id starts with.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "../command_run.h"
#include "daemon_process.h"

namespace isocorr {
namespace {

namespace fs = std::filesystem;
namespace v1 = ::isocorr::v1;
using testing::Daemon;

// A scratch directory for one test, removed after it, with the CLI run from it.
struct Scratch {
  explicit Scratch(const std::string& name)
      : dir(fs::temp_directory_path() / ("isocorr_" + name + "_" + std::to_string(::getpid()))) {
    fs::create_directories(dir);
  }
  ~Scratch() { fs::remove_all(dir); }
  testing::CommandResult run(const std::vector<std::string>& args) const {
    return testing::run_command(ISOCORR_BINARY, args, dir);
  }
  // a.off and b.off: the creature at rest and posed, at subdivision `level`.
  bool make_pair(unsigned level) const {
    return run({"generate", "creature", (dir / "a.off").string(), "--level", std::to_string(level)}).code == 0 &&
           run({"generate", "creature", (dir / "b.off").string(), "--level", std::to_string(level), "--pose", "0.5"})
                   .code == 0;
  }
  const fs::path dir;
};

TEST(SeveralServers, JobsAreSpreadOverAllAndAnsweredByIdFromTheServerThatRanThem) {
  const Scratch scratch("several");
  const fs::path& dir = scratch.dir;
  const auto run = [&scratch](const std::vector<std::string>& args) { return scratch.run(args); };
  ASSERT_TRUE(scratch.make_pair(2));
  std::vector<std::unique_ptr<Daemon>> daemons;
  std::string list;
  for (int k = 0; k < 3; ++k) {
    daemons.push_back(std::make_unique<Daemon>(std::vector<std::string>{"--server-id", "isocorr-" + std::to_string(k),
                                                                        "--workers", "1"}));
    ASSERT_TRUE(daemons.back()->started()) << daemons.back()->log();
    list += (k ? "," : "") + std::string("127.0.0.1:") + std::to_string(daemons.back()->port());
  }

  std::vector<std::string> ids;
  std::map<std::string, int> per_server;
  // Each client process's balancer starts at a random server, so how many jobs each server gets
  // is random: at least 30 jobs, and more until every server has one (all three reached within 90
  // fails with chance below 3 (2/3)^90 < 1e-15). A least count of three per server out of 30, as
  // this test asked before, failed about one run in 500 by the binomial tail alone.
  for (int j = 0; j < 90 && (j < 30 || per_server.size() < 3); ++j) {
    auto r = run({"--server", list, "submit", (dir / "a.off").string(), (dir / "b.off").string(), "-n", "20",
                  "--seed", std::to_string(j + 1), "--max-generations", "40"});
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string id = r.out.substr(0, r.out.find('\n'));
    ids.push_back(id);
    ++per_server[id.substr(0, id.rfind('-'))];
  }
  // Spread over all three.
  ASSERT_EQ(per_server.size(), 3u);

  for (const auto& id : ids) {
    auto watched = run({"--server", list, "watch", id, "-q"});
    EXPECT_EQ(watched.code, 0) << id << ": " << watched.err;
    auto got = run({"--server", list, "get", id});
    EXPECT_EQ(got.code, 0) << id << ": " << got.err;
    EXPECT_EQ(got.out.rfind(id + " succeeded", 0), 0u) << got.out;
    // Held by the server its id names, and by no other.
    const int owner = id[std::string("isocorr-").size()] - '0';
    for (int k = 0; k < 3; ++k) {
      grpc::ClientContext ctx;
      v1::GetJobRequest request;
      request.set_job_id(id);
      v1::Job job;
      const grpc::Status s = daemons[static_cast<std::size_t>(k)]->stub()->GetJob(&ctx, request, &job);
      EXPECT_EQ(s.ok(), k == owner) << id << " on server " << k;
    }
  }
  // The list shows every server's jobs; a job of a server not in the list is unknown.
  auto listed = run({"--server", list, "list"});
  ASSERT_EQ(listed.code, 0) << listed.err;
  for (const auto& id : ids) EXPECT_NE(listed.out.find(id), std::string::npos) << id;
  EXPECT_EQ(run({"--server", list, "get", "isocorr-7-00000001"}).code, 4);
  // dns:///NAME:PORT: new jobs over the balanced channel; a job's calls go to ID.NAME, the
  // StatefulSet pod convention (here isocorr-0.localhost: answered if the resolver knows it,
  // else a clear error naming where it looked).
  const std::string dns = "dns:///localhost:" + std::to_string(daemons[0]->port());
  auto via_dns = run({"--server", dns, "submit", (dir / "a.off").string(), (dir / "b.off").string(), "-n", "20",
                      "--max-generations", "10"});
  ASSERT_EQ(via_dns.code, 0) << via_dns.err;
  const std::string dns_id = via_dns.out.substr(0, via_dns.out.find('\n'));
  EXPECT_EQ(dns_id.rfind("isocorr-0-", 0), 0u) << dns_id;
  auto routed = run({"--server", dns, "get", dns_id});
  if (routed.code != 0) {
    EXPECT_EQ(routed.code, 5) << routed.err;
    EXPECT_NE(routed.err.find("dns:///isocorr-0.localhost:"), std::string::npos) << routed.err;
  }
  // Uploads need one server.
  auto upload = run({"--server", list, "upload", (dir / "a.off").string()});
  EXPECT_EQ(upload.code, 3);
  EXPECT_NE(upload.err.find("one server"), std::string::npos) << upload.err;
  // Names in a list are resolved: the same servers as "localhost".
  std::string by_name = list;
  for (std::size_t at; (at = by_name.find("127.0.0.1")) != std::string::npos;) by_name.replace(at, 9, "localhost");
  auto named = run({"--server", by_name, "get", ids.front()});
  EXPECT_EQ(named.code, 0) << by_name << ": " << named.err;
  auto unknown = run({"--server", "no-such-host.invalid:1,localhost:2", "list"});
  EXPECT_EQ(unknown.code, 5);
  EXPECT_NE(unknown.err.find("cannot resolve"), std::string::npos) << unknown.err;
}


// Daemons started without --server-id each draw an id of their own, so job ids never collide,
// and every job's result comes back from the daemon that ran it (its seed and id in the result).
TEST(SeveralServers, DefaultServerIdsAreUniqueAndEveryJobComesBackFromItsOwnServer) {
  const Scratch scratch("default_ids");
  const fs::path& dir = scratch.dir;
  const auto run = [&scratch](const std::vector<std::string>& args) { return scratch.run(args); };
  ASSERT_TRUE(scratch.make_pair(2));
  std::vector<std::unique_ptr<Daemon>> daemons;
  std::string list;
  std::set<std::string> server_ids;
  for (int k = 0; k < 3; ++k) {
    daemons.push_back(std::make_unique<Daemon>(std::vector<std::string>{"--workers", "1"}));
    ASSERT_TRUE(daemons.back()->started()) << daemons.back()->log();
    list += (k ? "," : "") + std::string("127.0.0.1:") + std::to_string(daemons.back()->port());
    grpc::ClientContext ctx;
    v1::ServerInfo info;
    ASSERT_TRUE(daemons.back()->stub()->GetServerInfo(&ctx, v1::GetServerInfoRequest{}, &info).ok());
    server_ids.insert(info.server_id());
  }
  EXPECT_EQ(server_ids.size(), 3u) << "each daemon draws its own id";

  std::map<std::string, std::uint64_t> seed_of;
  for (std::uint64_t seed = 101; seed <= 109; ++seed) {
    auto r = run({"--server", list, "submit", (dir / "a.off").string(), (dir / "b.off").string(), "-n", "20",
                  "--seed", std::to_string(seed), "--max-generations", "20"});
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string id = r.out.substr(0, r.out.find('\n'));
    EXPECT_EQ(seed_of.count(id), 0u) << "job id " << id << " given out twice";
    seed_of[id] = seed;
  }
  ASSERT_EQ(seed_of.size(), 9u);
  for (const auto& [id, seed] : seed_of) {
    ASSERT_EQ(run({"--server", list, "watch", id, "-q"}).code, 0) << id;
    const fs::path json = dir / "result.json";
    auto got = run({"--server", list, "get", id, "--json", json.string()});
    ASSERT_EQ(got.code, 0) << id << ": " << got.err;
    const auto j = nlohmann::json::parse(testing::slurp(json));
    EXPECT_EQ(j.at("job_id").get<std::string>(), id);
    EXPECT_EQ(j.at("seed").get<std::uint64_t>(), seed) << id << " came back with another job's result";
  }
  // A daemon restarted on its data directory keeps its id and numbers on from where it was.
  const fs::path data = dir / "kept";
  std::string server_id, first_job;
  const auto submit_one = [&run](const Daemon& d, const fs::path& mesh) {
    auto r = run({"--server", "127.0.0.1:" + std::to_string(d.port()), "submit", mesh.string(), mesh.string(), "-n",
                  "10", "--max-generations", "5"});
    EXPECT_EQ(r.code, 0) << r.err;
    return r.out.substr(0, r.out.find('\n'));
  };
  {
    Daemon d({"--workers", "1"}, data);
    ASSERT_TRUE(d.started()) << d.log();
    first_job = submit_one(d, dir / "a.off");
    server_id = first_job.substr(0, first_job.rfind('-'));
  }
  {
    Daemon again({"--workers", "1"}, data);
    ASSERT_TRUE(again.started()) << again.log();
    const std::string next = submit_one(again, dir / "a.off");
    EXPECT_EQ(next.substr(0, next.rfind('-')), server_id);
    EXPECT_NE(next, first_job);
  }
}

// A draining daemon refuses new jobs as UNAVAILABLE; a client given several servers sends the job
// to another one instead of failing.
TEST(SeveralServers, ASubmissionRefusedByADrainingServerGoesToAnother) {
  const Scratch scratch("failover");
  const fs::path& dir = scratch.dir;
  const auto run = [&scratch](const std::vector<std::string>& args) { return scratch.run(args); };
  ASSERT_TRUE(scratch.make_pair(2));
  Daemon draining({"--server-id", "draining", "--workers", "1"});  // grace 2 s
  Daemon serving({"--server-id", "serving", "--workers", "1"});
  ASSERT_TRUE(draining.started() && serving.started());
  // A long job keeps the first daemon draining (accepting calls, refusing jobs) after SIGTERM.
  auto stub = draining.stub();
  {
    grpc::ClientContext ctx;
    v1::Job job;
    auto long_job = testing::creature_job(4, 0.7, 150);
    long_job.mutable_options()->set_max_generations(1000);
    ASSERT_TRUE(stub->SubmitJob(&ctx, long_job, &job).ok());
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  draining.begin_stop();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const std::string list = "127.0.0.1:" + std::to_string(draining.port()) + ",127.0.0.1:" +
                           std::to_string(serving.port());
  for (int k = 0; k < 4; ++k) {
    auto r = run({"--server", list, "submit", (dir / "a.off").string(), (dir / "a.off").string(), "-n", "10",
                  "--max-generations", "5"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.out.rfind("serving-", 0), 0u) << r.out;
  }
}

// Two daemons given the same --server-id: the client refuses to pick one for a job of that id
// (either could answer with its own job of the same number) and says why.
TEST(SeveralServers, TwoServersWithOneIdAreRefusedNotGuessed) {
  const Scratch scratch("same_ids");
  const fs::path& dir = scratch.dir;
  const auto run = [&scratch](const std::vector<std::string>& args) { return scratch.run(args); };
  ASSERT_TRUE(scratch.make_pair(1));
  Daemon first({"--server-id", "twin", "--workers", "1"}), second({"--server-id", "twin", "--workers", "1"});
  ASSERT_TRUE(first.started() && second.started());
  const std::string list = "127.0.0.1:" + std::to_string(first.port()) + ",127.0.0.1:" + std::to_string(second.port());
  auto submitted = run({"--server", "127.0.0.1:" + std::to_string(first.port()), "submit", (dir / "a.off").string(),
                        (dir / "a.off").string(), "-n", "10", "--max-generations", "5"});
  ASSERT_EQ(submitted.code, 0) << submitted.err;
  const std::string id = submitted.out.substr(0, submitted.out.find('\n'));
  auto got = run({"--server", list, "get", id});
  EXPECT_EQ(got.code, 3) << got.out << got.err;
  EXPECT_NE(got.err.find("both have the server id 'twin'"), std::string::npos) << got.err;
}

}  // namespace
}  // namespace isocorr
