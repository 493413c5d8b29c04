// Fair shares between clients within one priority: start-time fair queuing (Goyal, Vin and Cheng,
// SIGCOMM 1996) on jobs instead of packets. Every job gets two tags when it is queued: its start
// tag S = max(V, F_last) and its finish tag F = S + 1/weight, where F_last is the largest finish
// tag of the same client's queued or running jobs at that priority (none: 0) and V, the
// priority's virtual time, is the largest start tag of a job that started there. The queue serves
// higher priorities first and, within one, the smallest start tag (then submission order): a
// client that queues 40 jobs at once gets tags 0, 1, 2, ... while one that submits a job later
// starts at V, next in line, so every client waiting gets a worker in turn, a client of weight 2
// twice as often as one of weight 1. A client with nothing queued or running starts afresh at V
// (no credit saved up while idle, no debt kept from cancelled jobs).
//
// The rule in one place for both stores: the in-memory queue of the JobManager uses FairShare
// below; the PostgreSQL store computes the same tags in SQL (postgres_job_store.cpp) from the
// same definitions.
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <utility>

namespace isocorr::jobs {

// A job's place among its priority's jobs.
struct FairTag {
  double start = 0;   // S: the queue's order within a priority (smaller first)
  double finish = 0;  // F = S + 1 / weight
};

// The weight a client gets when none is configured.
inline constexpr double kDefaultShareWeight = 1.0;

// The tags of a client's next job: start = max(virtual_time, last_finish), finish = start +
// 1 / weight. `weight` > 0 (a weight <= 0 or not finite counts as kDefaultShareWeight). O(1).
FairTag next_fair_tag(double virtual_time, double last_finish, double weight);

// The bookkeeping of the in-memory queue: per priority its virtual time, per (priority, client)
// the finish tags of the client's queued and running jobs. Not thread-safe (the JobManager holds
// its lock). Clients are the JobManager's quota keys ("client:NAME", "peer:HOST").
class FairShare {
 public:
  // Tags for a new job of `client` at `priority`, and counts it as active. O(log n).
  FairTag admit(std::int64_t priority, const std::string& client, double weight);
  // Counts a job with known tags as active (recovered from the store). O(log n).
  void restore(std::int64_t priority, const std::string& client, const FairTag& tag);
  // A job with `tag` started: the priority's virtual time reaches its start tag. O(log n).
  void started(std::int64_t priority, const FairTag& tag);
  // A job admitted or restored ended (or was never accepted): it no longer counts. O(log n).
  void ended(std::int64_t priority, const std::string& client, const FairTag& tag);
  double virtual_time(std::int64_t priority) const;

 private:
  std::map<std::int64_t, double> virtual_time_;
  std::map<std::pair<std::int64_t, std::string>, std::multiset<double>> active_finish_;
};

}  // namespace isocorr::jobs
