// The same job-layer behaviour with each store (parameterised: "sqlite", "postgres"): a job runs
// to its result and a watcher sees every event, clients are served in turn, a late client's job
// runs next, a queued job is cancelled. Then what only the shared queue does: a job submitted to
// one manager is run by another on the same database, its watcher on the first sees every event
// and the final one, and a job whose lease lapses runs again from the start with the same result.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "isocorr/jobs/job_manager.h"
#include "isocorr/jobs/pg_connection.h"
#include "isocorr/jobs/shape_cache.h"
#include "isocorr/mesh/mesh_io.h"
#include "isocorr/mesh/procedural_shapes.h"
#include "test_stores.h"

namespace isocorr::jobs {
namespace {

using namespace std::chrono_literals;
using testing::open_store;

JobSpec creature_job(std::uint64_t seed = 3, unsigned generations = 40) {
  JobSpec spec;
  for (auto* side : {&spec.source, &spec.target}) {
    side->kind = ShapeInput::Kind::kInlineMesh;
    side->inline_format = MeshFormat::kOff;
  }
  spec.source.inline_bytes = mesh_to_off_text(make_creature({.subdivisions = 2}));
  spec.target.inline_bytes = mesh_to_off_text(make_creature({.subdivisions = 2, .pose = 0.4}));
  spec.options.samples = 20;
  spec.options.seed = seed;
  spec.options.threads = 1;
  spec.options.ga.max_generations = generations;
  return spec;
}

JobManagerOptions manager_options(bool start, double lease_seconds = 15) {
  JobManagerOptions o;
  o.workers = 1;
  o.start_workers = start;
  o.lease_seconds = lease_seconds;
  o.poll_interval = 200ms;
  return o;
}

std::vector<JobEvent> follow(JobWatch& watch, std::chrono::seconds limit = 60s) {
  std::vector<JobEvent> all;
  std::uint64_t next = 1;
  const auto until = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < until) {
    std::vector<JobEvent> batch;
    const bool more = wait_events(watch.record(), next, batch, std::chrono::steady_clock::now() + 100ms);
    for (auto& e : batch) {
      next = e.sequence + 1;
      all.push_back(std::move(e));
    }
    if (!more) break;
  }
  return all;
}

JobSnapshot wait_finished(JobManager& jobs, const std::string& id, std::chrono::seconds limit = 60s) {
  const auto until = std::chrono::steady_clock::now() + limit;
  auto job = jobs.get(id);
  while (job && !is_finished(job->state) && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(20ms);
    job = jobs.get(id);
  }
  EXPECT_TRUE(job) << job.error().message;
  return job ? *job : JobSnapshot{};
}

class EachStore : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    store_ = open_store(GetParam());
    if (!store_) GTEST_SKIP() << testing::kSkipPostgres;
  }
  std::unique_ptr<testing::TestStore> store_;
  ShapeCache cache_{64 << 20};
};

TEST_P(EachStore, AJobRunsToItsResultAndAWatcherSeesEveryEventInOrder) {
  JobManager jobs(*store_->meshes, cache_, *store_->store, manager_options(true));
  std::unique_ptr<JobWatch> watch;
  auto job = jobs.submit(creature_job(), "alice", "", &watch);
  ASSERT_TRUE(job) << job.error().message;
  const auto events = follow(*watch);
  ASSERT_GE(events.size(), 5u);
  EXPECT_TRUE(std::holds_alternative<QueuedEvent>(events.front().body));
  ASSERT_TRUE(events.back().is_finished());
  for (std::size_t i = 1; i < events.size(); ++i) EXPECT_GT(events[i].sequence, events[i - 1].sequence);
  const auto done = jobs.get(job->id, "alice");
  ASSERT_TRUE(done);
  ASSERT_EQ(done->state, JobState::kSucceeded) << (done->error ? done->error->message : "");
  ASSERT_TRUE(done->result);
  EXPECT_EQ(done->result->matches.size(), 20u);
  EXPECT_FALSE(jobs.get(job->id, "bob")) << "another client's job is unknown";
  const auto listed = jobs.list(0, "alice");
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed[0].id, job->id);
}

TEST_P(EachStore, ClientsAreServedInTurnAndByWeight) {
  auto options = manager_options(false);
  options.share_weights = {{"client:w", 2.0}};
  JobManager jobs(*store_->meshes, cache_, *store_->store, options);
  std::vector<std::pair<std::string, char>> submitted;
  for (const char client : std::string("aaaabbcwww")) {
    auto job = jobs.submit(creature_job(), "", std::string("client:") + client);
    ASSERT_TRUE(job) << job.error().message;
    submitted.emplace_back(job->id, client);
  }
  std::string order(submitted.size(), '?');
  for (const auto& [id, client] : submitted) {
    const auto job = jobs.get(id);
    ASSERT_TRUE(job);
    ASSERT_LT(job->queue_position, order.size());
    order[job->queue_position] = client;
  }
  // a: 0 1 2 3, b: 0 1, c: 0, w (weight 2): 0 .5 1 — by start tag, then submission.
  EXPECT_EQ(order, "abcwwabwaa");
  const LiveCounts counts = jobs.live_counts();
  EXPECT_EQ(counts.queued_by_client.at("client:a"), 4u);
  EXPECT_EQ(counts.queued_by_priority.at(0), 10u);
  EXPECT_GE(counts.oldest_queued_seconds, 0.0);
}

TEST_P(EachStore, ALateClientsJobRunsNextNotBehindTheBatch) {
  JobManager jobs(*store_->meshes, cache_, *store_->store, manager_options(true));
  std::vector<std::string> batch;
  for (int i = 0; i < 5; ++i) {
    auto job = jobs.submit(creature_job(static_cast<std::uint64_t>(i + 1), 10), "", "client:alice");
    ASSERT_TRUE(job) << job.error().message;
    batch.push_back(job->id);
  }
  for (int i = 0; i < 5000 && jobs.get(batch[0])->state == JobState::kQueued; ++i) std::this_thread::sleep_for(1ms);
  auto bob = jobs.submit(creature_job(9, 10), "", "client:bob");
  ASSERT_TRUE(bob);
  // Alice's jobs still queued once bob's is: on a busy machine the worker may have gone on to
  // her next one already, and the first of them may be mid-claim (its state not yet written);
  // every later one must start after bob's.
  std::vector<std::size_t> queued_with_bob;
  for (std::size_t i = 0; i < batch.size(); ++i) {
    if (jobs.get(batch[i])->state == JobState::kQueued) queued_with_bob.push_back(i);
  }
  const auto last = wait_finished(jobs, batch.back());
  ASSERT_TRUE(is_finished(last.state));
  const double bob_started = wait_finished(jobs, bob->id).started_unix;
  ASSERT_GE(queued_with_bob.size(), 2u) << "the batch ran before bob's job was queued: make the jobs longer";
  for (std::size_t k = 1; k < queued_with_bob.size(); ++k) {
    const std::size_t i = queued_with_bob[k];
    EXPECT_LT(bob_started, wait_finished(jobs, batch[i]).started_unix) << "alice's job " << i;
  }
}

TEST_P(EachStore, AQueuedJobIsCancelled) {
  JobManager jobs(*store_->meshes, cache_, *store_->store, manager_options(false));
  auto job = jobs.submit(creature_job());
  ASSERT_TRUE(job);
  auto cancelled = jobs.cancel(job->id);
  ASSERT_TRUE(cancelled) << cancelled.error().message;
  EXPECT_EQ(cancelled->state, JobState::kCancelled);
  EXPECT_EQ(jobs.queued(), 0u);
}

INSTANTIATE_TEST_SUITE_P(Stores, EachStore, ::testing::Values("sqlite", "postgres"),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

// Two daemons' job layers on one database.
class SharedQueue2 : public ::testing::Test {
 protected:
  void SetUp() override {
    a_ = open_store("postgres");
    if (!a_) GTEST_SKIP() << testing::kSkipPostgres;
    b_ = open_store("postgres", a_->uri);
    ASSERT_TRUE(b_);
  }
  std::unique_ptr<testing::TestStore> a_, b_;
  ShapeCache cache_a_{64 << 20}, cache_b_{64 << 20};
};

TEST_F(SharedQueue2, AJobSubmittedToOneRunsOnTheOtherAndItsWatcherSeesEveryEvent) {
  JobManager a(*a_->meshes, cache_a_, *a_->store, manager_options(false));  // no workers
  JobManager b(*b_->meshes, cache_b_, *b_->store, manager_options(true));
  EXPECT_EQ(a.server_id(), b.server_id()) << "one service: the database's id";
  std::unique_ptr<JobWatch> watch;
  auto job = a.submit(creature_job(), "alice", "", &watch);
  ASSERT_TRUE(job) << job.error().message;
  const auto events = follow(*watch);
  ASSERT_FALSE(events.empty());
  ASSERT_TRUE(events.back().is_finished()) << "the final event reaches the first manager's watcher";
  bool saw_phase = false;
  for (const auto& e : events) saw_phase = saw_phase || std::holds_alternative<PhaseStartedEvent>(e.body);
  EXPECT_TRUE(saw_phase) << "progress of the other daemon's run arrives too";
  const auto on_a = a.get(job->id, "alice"), on_b = b.get(job->id, "alice");
  ASSERT_TRUE(on_a && on_b);
  ASSERT_EQ(on_a->state, JobState::kSucceeded);
  ASSERT_TRUE(on_a->result && on_b->result);
  EXPECT_EQ(on_a->result->matches.size(), on_b->result->matches.size());
  // The same job in one process alone gives the same map (same seed).
  auto local = open_store("sqlite");
  ShapeCache cache{64 << 20};
  JobManager alone(*local->meshes, cache, *local->store, manager_options(true));
  auto again = alone.submit(creature_job());
  ASSERT_TRUE(again);
  const auto reference = wait_finished(alone, again->id);
  ASSERT_TRUE(reference.result);
  ASSERT_EQ(reference.result->matches.size(), on_a->result->matches.size());
  for (std::size_t i = 0; i < reference.result->matches.size(); ++i) {
    EXPECT_EQ(reference.result->matches[i].target_vertex, on_a->result->matches[i].target_vertex);
  }
}

TEST_F(SharedQueue2, AJobWhoseLeaseLapsesRunsAgainElsewhereAndFinishesOnce) {
  // The job is claimed under a lease nobody renews (a daemon that died), then a manager with
  // workers takes it over once the lease lapses.
  auto* queue = a_->store->shared_queue();
  ASSERT_TRUE(queue);
  std::string id;
  {
    JobManager a(*a_->meshes, cache_a_, *a_->store, manager_options(false));
    auto job = a.submit(creature_job());
    ASSERT_TRUE(job);
    id = job->id;
  }
  auto claimed = queue->claim("dead-daemon/1", 1.0);
  ASSERT_TRUE(claimed && *claimed);
  EXPECT_EQ((*claimed)->job.id, id);
  JobManager b(*b_->meshes, cache_b_, *b_->store, manager_options(true));
  const auto done = wait_finished(b, id);
  ASSERT_EQ(done.state, JobState::kSucceeded) << (done.error ? done.error->message : "");
  StoredJob late{(*claimed)->order, done, (*claimed)->client, (*claimed)->fair};
  auto again = queue->finish("dead-daemon/1", late);
  ASSERT_TRUE(again);
  EXPECT_FALSE(*again) << "the dead worker's late end is not recorded: the job finishes once";
}

TEST(DatabaseUri, ThePasswordIsBlanked) {
  EXPECT_EQ(redact_database_uri("postgresql://isocorr:s3cret@db:5432/isocorr"), "postgresql://isocorr:***@db:5432/isocorr");
  EXPECT_EQ(redact_database_uri("host=db password=s3cret dbname=x"), "host=db password=*** dbname=x");
  EXPECT_EQ(redact_database_uri("postgresql://db/x?password=s3cret&sslmode=require"),
            "postgresql://db/x?password=***&sslmode=require");
  EXPECT_EQ(redact_database_uri("postgresql://isocorr@db/x"), "postgresql://isocorr@db/x");
}

}  // namespace
}  // namespace isocorr::jobs
