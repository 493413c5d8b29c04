#include "isocorr/jobs/fair_share.h"

#include <algorithm>
#include <cmath>

namespace isocorr::jobs {

FairTag next_fair_tag(double virtual_time, double last_finish, double weight) {
  if (!(weight > 0) || !std::isfinite(weight)) weight = kDefaultShareWeight;
  const double start = std::max(virtual_time, last_finish);
  return {start, start + 1.0 / weight};
}

FairTag FairShare::admit(std::int64_t priority, const std::string& client, double weight) {
  auto& finishes = active_finish_[{priority, client}];
  const double last = finishes.empty() ? 0.0 : *finishes.rbegin();
  const FairTag tag = next_fair_tag(virtual_time(priority), last, weight);
  finishes.insert(tag.finish);
  return tag;
}

void FairShare::restore(std::int64_t priority, const std::string& client, const FairTag& tag) {
  active_finish_[{priority, client}].insert(tag.finish);
}

void FairShare::started(std::int64_t priority, const FairTag& tag) {
  double& v = virtual_time_[priority];
  v = std::max(v, tag.start);
}

void FairShare::ended(std::int64_t priority, const std::string& client, const FairTag& tag) {
  auto it = active_finish_.find({priority, client});
  if (it == active_finish_.end()) return;
  if (auto f = it->second.find(tag.finish); f != it->second.end()) it->second.erase(f);
  // Idle now: its next job starts afresh at the virtual time.
  if (it->second.empty()) active_finish_.erase(it);
}

double FairShare::virtual_time(std::int64_t priority) const {
  auto it = virtual_time_.find(priority);
  return it == virtual_time_.end() ? 0.0 : it->second;
}

}  // namespace isocorr::jobs
