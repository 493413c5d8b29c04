#include "isocorr/jobs/event_log.h"

#include <algorithm>

namespace isocorr::jobs {

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::vector<std::function<void()>> append_locked(JobRecord& record, JobEventBody body, double time_unix) {
  const std::uint64_t sequence = record.events.empty() ? 1 : record.events.back().sequence + 1;
  record.events.push_back({sequence, time_unix > 0 ? time_unix : unix_now(), std::move(body)});
  record.changed.notify_all();
  std::vector<std::function<void()>> wake;
  wake.reserve(record.listeners.size());
  for (const auto& [id, f] : record.listeners) wake.push_back(f);
  return wake;
}

void append(JobRecord& record, JobEventBody body) {
  std::vector<std::function<void()>> wake;
  {
    const std::lock_guard<std::mutex> lock(record.mutex);
    wake = append_locked(record, std::move(body));
  }
  call_all(wake);
}

void call_all(const std::vector<std::function<void()>>& wake) {
  for (const auto& f : wake) f();
}

void compact_locked(JobRecord& record) {
  std::vector<JobEvent> kept;
  kept.reserve(64);
  for (std::size_t i = 0; i < record.events.size(); ++i) {
    const JobEventBody& b = record.events[i].body;
    const bool progress = std::holds_alternative<GenerationEvent>(b) || std::holds_alternative<AdaptiveSamplingStats>(b);
    const bool last_of_run = i + 1 == record.events.size() || record.events[i + 1].body.index() != b.index();
    if (!progress || last_of_run) kept.push_back(std::move(record.events[i]));
  }
  record.events = std::move(kept);
}

bool wait_events(JobRecord& record, std::uint64_t next_sequence, std::vector<JobEvent>& out,
                 std::chrono::steady_clock::time_point until) {
  std::unique_lock<std::mutex> lock(record.mutex);
  const auto first_new = [&] {
    return std::lower_bound(record.events.begin(), record.events.end(), next_sequence,
                            [](const JobEvent& e, std::uint64_t s) { return e.sequence < s; });
  };
  record.changed.wait_until(lock, until, [&] { return first_new() != record.events.end() || record.finished(); });
  for (auto it = first_new(); it != record.events.end(); ++it) out.push_back(*it);
  const bool last_seen = !record.events.empty() && record.events.back().is_finished() &&
                         (out.empty() ? next_sequence > record.events.back().sequence : out.back().is_finished());
  return !last_seen;
}

JobWatch::JobWatch(std::shared_ptr<JobRecord> record) : record_(std::move(record)) {
  const std::lock_guard<std::mutex> lock(record_->mutex);
  ++record_->watchers;
}

void JobWatch::on_event(std::function<void()> wake) {
  const std::lock_guard<std::mutex> lock(record_->mutex);
  if (listener_ != 0) record_->listeners.erase(listener_);
  listener_ = record_->next_listener++;
  record_->listeners.emplace(listener_, std::move(wake));
}

JobWatch::~JobWatch() {
  if (!record_) return;
  const std::lock_guard<std::mutex> lock(record_->mutex);
  if (listener_ != 0) record_->listeners.erase(listener_);
  if (--record_->watchers == 0 && record_->finished()) compact_locked(*record_);
}

}  // namespace isocorr::jobs
