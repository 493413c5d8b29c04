#include "isocorr/util/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace isocorr {
namespace {

// The chunks of one parallel_for call.
struct Group {
  explicit Group(std::size_t chunks) : pending(chunks) {}
  std::atomic<std::size_t> pending;
  std::mutex mutex;                 // guards error
  std::exception_ptr error;         // the first exception a chunk threw
};

struct Task {
  const std::function<void(std::size_t, std::size_t)>* body = nullptr;
  std::size_t begin = 0, end = 0;
  Group* group = nullptr;
};

// Worker threads waiting for chunks; grown on demand, joined at process exit.
class Pool {
 public:
  static Pool& instance() {
    static Pool pool;
    return pool;
  }
  ~Pool() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    for (auto& t : threads_) t.join();
  }
  // Queues the tasks, starting threads until there are at least `workers`.
  void submit(const std::vector<Task>& tasks, std::size_t workers) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      while (threads_.size() < workers) threads_.emplace_back([this] { loop(); });
      queue_.insert(queue_.end(), tasks.begin(), tasks.end());
    }
    wake_.notify_all();
    waiting_.notify_all();
  }
  // Returns once every chunk of `group` has run, running queued chunks on the calling thread
  // meanwhile: the group's own first, else any other call's (a call nested in a chunk that
  // another thread runs, queued after this thread had run out of work: were this thread to
  // sleep, that call's chunks would wait for their own caller to finish its part, on one core).
  void wait(Group& group) {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      if (group.pending.load() == 0) return;
      if (queue_.empty()) {
        waiting_.wait(lock);  // a new chunk, or a group finished
        continue;
      }
      auto it = std::find_if(queue_.begin(), queue_.end(), [&group](const Task& q) { return q.group == &group; });
      if (it == queue_.end()) it = queue_.begin();
      const Task t = *it;
      queue_.erase(it);
      lock.unlock();
      run(t);
      lock.lock();
    }
  }
  // Runs one chunk; the last chunk of a group wakes the threads waiting in wait().
  void run(const Task& t) {
    try {
      (*t.body)(t.begin, t.end);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(t.group->mutex);
      if (!t.group->error) t.group->error = std::current_exception();
    }
    // The group is not touched after the count reaches 0: its waiter may destroy it then. The
    // notification is under the pool's lock, so a waiter that saw a count above 0 under that
    // lock is already waiting. Only threads in wait() are woken, not idle workers.
    if (t.group->pending.fetch_sub(1) == 1) {
      const std::lock_guard<std::mutex> lock(mutex_);
      waiting_.notify_all();
    }
  }
  std::size_t threads() {
    const std::lock_guard<std::mutex> lock(mutex_);
    return threads_.size();
  }

 private:
  void loop() {
    for (;;) {
      Task t;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
        if (queue_.empty()) return;  // stopping
        t = queue_.front();
        queue_.pop_front();
      }
      run(t);
    }
  }
  std::mutex mutex_;  // guards queue_, threads_, stopping_
  std::condition_variable wake_;     // new chunks, for the workers
  std::condition_variable waiting_;  // new chunks or a group finished, for the threads in wait()
  std::deque<Task> queue_;
  std::vector<std::thread> threads_;
  bool stopping_ = false;
};

}  // namespace

unsigned default_thread_count() { return std::max(1u, std::thread::hardware_concurrency()); }

std::size_t parallel_pool_threads() { return Pool::instance().threads(); }

void parallel_for(std::size_t n, unsigned threads,
                  const std::function<void(std::size_t, std::size_t)>& body) {
  if (threads == 0) threads = default_thread_count();
  const std::size_t t = std::min<std::size_t>(threads, n);
  if (t <= 1) {
    if (n > 0) body(0, n);
    return;
  }
  const std::size_t chunk = (n + t - 1) / t;
  std::vector<Task> tasks;
  std::size_t chunks = 1;
  for (std::size_t k = 1; k < t; ++k) chunks += k * chunk < n ? 1 : 0;
  Group group(chunks);
  for (std::size_t k = 1; k < t; ++k) {
    const std::size_t b = k * chunk, e = std::min(n, b + chunk);
    if (b < e) tasks.push_back({&body, b, e, &group});
  }
  Pool& pool = Pool::instance();
  pool.submit(tasks, t - 1);
  pool.run({&body, 0, std::min(n, chunk), &group});
  pool.wait(group);
  if (group.error) std::rethrow_exception(group.error);
}

void parallel_for_dynamic(std::size_t n, unsigned threads, std::size_t grain,
                          const std::function<void(std::size_t, std::size_t)>& body) {
  if (threads == 0) threads = default_thread_count();
  grain = std::max<std::size_t>(1, grain);
  const std::size_t blocks = (n + grain - 1) / grain;
  std::atomic<std::size_t> next{0};
  parallel_for(std::min<std::size_t>(threads, blocks), threads, [&](std::size_t, std::size_t) {
    for (std::size_t b = next.fetch_add(1); b < blocks; b = next.fetch_add(1)) {
      body(b * grain, std::min(n, (b + 1) * grain));
    }
  });
}

}  // namespace isocorr
