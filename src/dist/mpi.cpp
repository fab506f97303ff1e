#include "dist/mpi.h"

#include <mpi.h>
#include <tbb/parallel_for.h>
#include <tbb/global_control.h>
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <atomic>
#include <deque>
#include <exception>
#include <mutex>
#include <functional>
#include <limits>
#include <thread>

#include <fmt/format.h>

#include "core/error.h"
#include "core/sampling.h"
#include "render/wire.h"

namespace candela {

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kTagResult = 11;  // worker -> server: results of the last tiles, and how many more it wants
constexpr int kTagWork = 12;    // server -> worker: tiles with their inputs (none: this run is over)
constexpr int kTagSum = 13;     // worker -> server: its part of sum_to_server

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
// This thread's CPU time: what the server's own work costs, whether or not other ranks on its cores
// preempt it (wall time would count their turns too)
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// Between two polls of MPI: a large message moves in fragments, each needing a poll on both sides, so
// the first 0.5 ms of a wait only yield; a longer wait (a tile being rendered, an idle user) sleeps a
// little, leaving the cores to the renderers.
void backoff(Clock::time_point since) {
  if (seconds_since(since) < 0.0005) std::this_thread::yield();
  else std::this_thread::sleep_for(std::chrono::microseconds(50));
}

int g_error_fd = STDERR_FILENO;  // workers: the original stderr (theirs goes to /dev/null)

[[noreturn]] void stop_job(const std::string& message, int code) {
  const std::string line = "candela: " + message + "\n";
  std::fflush(stderr);
  ssize_t ignored = ::write(g_error_fd, line.data(), line.size());
  (void)ignored;
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

int checked_count(size_t n) {
  if (n > size_t(std::numeric_limits<int>::max())) stop_job(fmt::format("a message of {} bytes is too large for MPI", n), 3);
  return int(n);
}

// The server of a distributed render is stopped from outside (mpirun ends the job when a rank dies):
// one clear line on the way out.
extern "C" void on_terminate(int) {
  static const char msg[] =
      "candela: the distributed render was stopped by mpirun (a rank died, was killed or lost its "
      "connection); the last checkpoint, if any, is kept\n";
  ssize_t ignored = ::write(STDERR_FILENO, msg, sizeof(msg) - 1);
  (void)ignored;
  std::_Exit(3);
}

// The tiles of one run, handed out in order until they run out or the run's stop() holds (checked
// before every hand-out, under the lock: the server's thread and its render threads both take tiles).
class TileQueue {
 public:
  TileQueue(size_t count, const std::function<bool()>& stop) : count_(count), stop_(stop) {}
  // Up to `n` tiles (none: the run is over for whoever asked)
  std::vector<size_t> take(size_t n) {
    std::lock_guard lock(m_);
    std::vector<size_t> out;
    if (!stopped_) stopped_ = stop_();
    while (!stopped_ && next_ < count_ && out.size() < n) out.push_back(next_++);
    return out;
  }

 private:
  std::mutex m_;
  const size_t count_;
  const std::function<bool()>& stop_;
  size_t next_ = 0;
  bool stopped_ = false;
};

// The server's share of a run's tiles: `threads` threads take tiles from the queue, render them with
// the run's work (its input taken here, as a worker would receive it) and leave the results for the
// serving thread to collect. A tile that throws stops this share and rethrows on the serving thread.
class LocalShare {
 public:
  using Bytes = TileFarm::Bytes;
  LocalShare(TileQueue& queue, const std::function<Bytes(size_t)>& input,
             const std::function<Bytes(size_t, std::span<const std::byte>)>& work, int threads) {
    running_ = threads;
    for (int i = 0; i < threads; ++i)
      threads_.emplace_back([this, &queue, &input, &work] {
        try {
          for (std::vector<size_t> t = queue.take(1); !t.empty() && !failed_; t = queue.take(1)) {
            const Bytes in = input(t[0]);
            Bytes out = work(t[0], in);
            std::lock_guard lock(m_);
            done_.emplace_back(t[0], std::move(out));
          }
        } catch (...) {
          std::lock_guard lock(m_);
          if (!error_) error_ = std::current_exception();
          failed_ = true;
        }
        --running_;
      });
  }
  ~LocalShare() {
    failed_ = true;
    for (std::thread& t : threads_)
      if (t.joinable()) t.join();
  }
  bool running() const { return running_.load() > 0; }
  std::vector<std::pair<size_t, Bytes>> take_done() {
    std::lock_guard lock(m_);
    if (error_) std::rethrow_exception(error_);
    std::vector<std::pair<size_t, Bytes>> out(std::make_move_iterator(done_.begin()), std::make_move_iterator(done_.end()));
    done_.clear();
    return out;
  }
  // Waits for the threads; the results not taken yet
  std::vector<std::pair<size_t, Bytes>> finish() {
    for (std::thread& t : threads_) t.join();
    return take_done();
  }

 private:
  std::mutex m_;
  std::deque<std::pair<size_t, Bytes>> done_;
  std::vector<std::thread> threads_;
  std::atomic<int> running_{0};
  std::atomic<bool> failed_{false};
  std::exception_ptr error_;
};

class MpiFarm final : public TileFarm {
 public:
  MpiFarm(int rank, int size, std::vector<std::string> hosts) : rank_(rank), size_(size), hosts_(std::move(hosts)) {
    stats_.tiles_by_rank.assign(size_t(size), 0);
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  double timeout = 120;

  size_t run(size_t count, const std::function<Bytes(size_t)>& input,
             const std::function<Bytes(size_t, std::span<const std::byte>)>& work,
             const std::function<void(size_t, std::span<const std::byte>)>& collect,
             const std::function<bool()>& stop) override {
    const auto t0 = Clock::now();
    const size_t n = rank_ == 0 ? serve(count, input, work, collect, stop) : render(work);
    stats_.run_seconds += seconds_since(t0);
    return n;
  }
  FarmStats stats() const override { return stats_; }

  void broadcast(Bytes& data, bool idle) override {
    uint64_t n = data.size();
    MPI_Request r;
    MPI_Ibcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD, &r);
    wait(r, "a broadcast every rank joins", idle);
    data.resize(size_t(n));
    if (n == 0) return;
    MPI_Ibcast(data.data(), checked_count(data.size()), MPI_BYTE, 0, MPI_COMM_WORLD, &r);
    wait(r, "a broadcast every rank joins");
    stats_.bytes_to_workers += uint64_t(size_ - 1) * (n + 8);
  }

  // One message per worker rather than MPI_Ireduce, so that a timeout can name the ranks whose part
  // never came. Integer sums: the order of arrival does not matter.
  void sum_to_server(std::vector<uint64_t>& values) override {
    const int n = checked_count(values.size());
    if (rank_ != 0) {
      MPI_Request r;
      MPI_Isend(values.data(), n, MPI_UINT64_T, 0, kTagSum, MPI_COMM_WORLD, &r);
      wait(r, "the server to take this rank's part of a sum");
      return;
    }
    std::vector<std::vector<uint64_t>> parts(size_t(size_), std::vector<uint64_t>(values.size()));
    std::vector<MPI_Request> requests(size_t(size_), MPI_REQUEST_NULL);
    for (int w = 1; w < size_; ++w)
      MPI_Irecv(parts[size_t(w)].data(), n, MPI_UINT64_T, w, kTagSum, MPI_COMM_WORLD, &requests[size_t(w)]);
    const auto t0 = Clock::now();
    for (int pending = size_ - 1; pending > 0;) {
      for (int w = 1; w < size_; ++w) {
        if (requests[size_t(w)] == MPI_REQUEST_NULL) continue;
        int flag = 0;
        MPI_Test(&requests[size_t(w)], &flag, MPI_STATUS_IGNORE);  // sets the request to MPI_REQUEST_NULL when done
        if (!flag) continue;
        for (size_t i = 0; i < values.size(); ++i) values[i] += parts[size_t(w)][i];
        --pending;
      }
      if (pending == 0) break;
      if (timeout > 0 && seconds_since(t0) > patience()) {
        std::string missing;
        for (int w = 1; w < size_; ++w)
          if (requests[size_t(w)] != MPI_REQUEST_NULL) {
            if (!missing.empty()) missing += ", ";
            missing += who(w);
          }
        stop_job(fmt::format("{}: waited {:.0f} s for the part of a sum that {} never sent (hung or died); stopping the "
                             "distributed render (the last checkpoint, if any, is kept)",
                             who(rank_), patience(), missing),
                 3);
      }
      backoff(t0);
    }
    stats_.bytes_to_server += uint64_t(size_ - 1) * values.size() * 8;
  }

  // How long this rank waits for others: the server the timeout, a worker twice as long, so that a
  // hung worker is named by the server first
  double patience() const { return rank_ == 0 ? timeout : 2 * timeout; }

  std::string who(int rank) const {
    return fmt::format("rank {} ({})", rank, size_t(rank) < hosts_.size() ? hosts_[size_t(rank)] : "?");
  }

 private:
  // Polls `r` to completion; past the timeout the job stops with a line naming what never came.
  void wait(MPI_Request& r, const char* what, bool idle = false) {
    const auto t0 = Clock::now();
    for (;;) {
      int flag = 0;
      MPI_Test(&r, &flag, MPI_STATUS_IGNORE);
      if (flag) return;
      if (idle && seconds_since(t0) > 0.1) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        continue;
      }
      if (timeout > 0 && seconds_since(t0) > patience())
        stop_job(fmt::format("{}: waited {:.0f} s for {}, which never came (a rank hung or died); stopping the distributed "
                             "render (the last checkpoint, if any, is kept)",
                             who(rank_), patience(), what),
                 3);
      backoff(t0);
    }
  }

  // The server: hands tiles to the workers as they ask, and renders tiles itself on `local` threads of
  // its own (the threads serving leaves idle: the serving thread mostly waits), all from one queue, so
  // a faster rank takes more; every result is collected on this thread, in arrival order.
  size_t serve(size_t count, const std::function<Bytes(size_t)>& input,
               const std::function<Bytes(size_t, std::span<const std::byte>)>& work,
               const std::function<void(size_t, std::span<const std::byte>)>& collect, const std::function<bool()>& stop) {
    std::vector<size_t> outstanding(size_t(size_), 0);
    std::vector<uint8_t> done(size_t(size_), 0);
    std::vector<int> owner(count, 0);  // the worker each tile was handed to (0: none, the server, or collected)
    std::deque<Send> sends;
    std::vector<Clock::time_point> since(size_t(size_), Clock::now());
    size_t collected = 0;
    int finished = 0;
    TileQueue queue{count, stop};
    LocalShare local(queue, input, work, local_threads());
    auto idle_since = Clock::now();
    while (finished < size_ - 1 || local.running()) {
      // The server's own tiles that are done
      for (auto& [t, b] : local.take_done()) {
        const double cpu0 = thread_cpu_seconds();
        collect(t, b);
        stats_.server_busy_seconds += thread_cpu_seconds() - cpu0;
        ++collected;
        ++stats_.tiles;
        ++stats_.tiles_by_rank[0];
        idle_since = Clock::now();
      }
      MPI_Status st;
      int flag = 0;
      if (finished < size_ - 1) MPI_Iprobe(MPI_ANY_SOURCE, kTagResult, MPI_COMM_WORLD, &flag, &st);
      if (!flag) {
        reap(sends, false);
        // A worker not done with this run that has been silent too long: rendering tiles it never
        // returns, or never asking at all
        for (int w = 1; w < size_; ++w)
          if (timeout > 0 && !done[size_t(w)] && seconds_since(since[size_t(w)]) > timeout)
            stop_job(outstanding[size_t(w)] > 0
                         ? fmt::format("{} has sent nothing for {:.0f} s while rendering {} tile(s) (it hung or died); "
                                       "stopping the distributed render (the last checkpoint, if any, is kept)",
                                       who(w), timeout, outstanding[size_t(w)])
                         : fmt::format("{} has not asked for tiles for {:.0f} s (it hung, died or is doing something "
                                       "else); stopping the distributed render (the last checkpoint, if any, is kept)",
                                       who(w), timeout),
                     3);
        backoff(idle_since);
        continue;
      }
      idle_since = Clock::now();
      int bytes = 0;
      MPI_Get_count(&st, MPI_BYTE, &bytes);
      Bytes msg(size_t(std::max(bytes, 0)));
      const int w = st.MPI_SOURCE;
      // Not a blocking receive: a large message needs its sender's help, and a sender that stops
      // half-way must not stall the server
      MPI_Request rr;
      MPI_Irecv(msg.data(), bytes, MPI_BYTE, w, kTagResult, MPI_COMM_WORLD, &rr);
      const std::string sender = who(w);
      wait(rr, fmt::format("the results of {}", sender).c_str());
      const double cpu_busy = thread_cpu_seconds();
      stats_.bytes_to_server += msg.size();
      WireReader r(msg);
      const uint32_t want = r.get<uint32_t>(), results = r.get<uint32_t>();
      for (uint32_t k = 0; k < results; ++k) {
        const uint64_t t = r.get<uint64_t>();
        const std::span<const std::byte> b = r.get_bytes();
        if (t >= count || owner[size_t(t)] != w)
          stop_job(fmt::format("{} returned tile {} of {}, which it was not rendering", who(w), t, count), 3);
        owner[size_t(t)] = 0;
        collect(size_t(t), b);
        --outstanding[size_t(w)];
        ++collected;
        ++stats_.tiles;
        ++stats_.tiles_by_rank[size_t(w)];
      }
      const std::vector<size_t> given = queue.take(std::max(want, 1u));
      const uint32_t give = uint32_t(given.size());
      WireWriter out;
      out.put(give);
      for (size_t t : given) {
        owner[t] = w;
        out.put(uint64_t(t));
        out.put_bytes(input(t));
      }
      outstanding[size_t(w)] += give;
      since[size_t(w)] = Clock::now();
      if (give == 0) {
        ++finished;
        done[size_t(w)] = 1;
      }
      // Sent without waiting: a worker that stopped taking messages must not stall the others (it
      // shows up above, holding tiles and silent)
      sends.push_back({w, out.take(), MPI_REQUEST_NULL, Clock::now()});
      Send& snd = sends.back();
      stats_.bytes_to_workers += snd.bytes.size();
      MPI_Isend(snd.bytes.data(), checked_count(snd.bytes.size()), MPI_BYTE, w, kTagWork, MPI_COMM_WORLD, &snd.request);
      stats_.server_busy_seconds += thread_cpu_seconds() - cpu_busy;
      reap(sends, false);
    }
    reap(sends, true);
    for (auto& [t, b] : local.finish()) {  // what the server's threads finished after the loop's last look
      collect(t, b);
      ++collected;
      ++stats_.tiles;
      ++stats_.tiles_by_rank[0];
    }
    return collected;
  }

  // The server's render threads: as many as this rank may use (--threads, else its cores).
  static int local_threads() {
    return int(std::max<size_t>(1, tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)));
  }

  struct Send {
    int worker;
    Bytes bytes;
    MPI_Request request;
    Clock::time_point since;
  };
  // Drops the sends that completed; with `all`, waits for the rest (a worker that takes none within
  // the timeout stops the job, named).
  void reap(std::deque<Send>& sends, bool all) {
    while (!sends.empty()) {
      int flag = 0;
      MPI_Test(&sends.front().request, &flag, MPI_STATUS_IGNORE);
      if (flag) {
        sends.pop_front();
        continue;
      }
      if (!all) return;
      if (timeout > 0 && seconds_since(sends.front().since) > timeout)
        stop_job(fmt::format("{} has not taken its tiles for {:.0f} s (it hung or died); stopping the distributed render "
                             "(the last checkpoint, if any, is kept)",
                             who(sends.front().worker), timeout),
                 3);
      backoff(sends.front().since);
    }
  }

  size_t render(const std::function<Bytes(size_t, std::span<const std::byte>)>& work) {
    const uint32_t want = uint32_t(std::max<size_t>(1, tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)));
    std::vector<std::pair<uint64_t, Bytes>> results;
    while (true) {
      WireWriter w;
      w.put(want);
      w.put(uint32_t(results.size()));
      for (const auto& [t, b] : results) {
        w.put(t);
        w.put_bytes(b);
      }
      const Bytes& wb = w.bytes();
      MPI_Request sr;
      MPI_Isend(wb.data(), checked_count(wb.size()), MPI_BYTE, 0, kTagResult, MPI_COMM_WORLD, &sr);
      wait(sr, "the server to take the results");
      // The server answers every request at once (tiles, or none: this run is over)
      MPI_Status st;
      const auto t0 = Clock::now();
      for (int flag = 0; !flag;) {
        MPI_Iprobe(0, kTagWork, MPI_COMM_WORLD, &flag, &st);
        if (flag) break;
        if (timeout > 0 && seconds_since(t0) > patience())
          stop_job(fmt::format("{}: the server ({}) sent nothing for {:.0f} s (it hung or died); stopping", who(rank_), who(0), patience()), 3);
        backoff(t0);
      }
      int bytes = 0;
      MPI_Get_count(&st, MPI_BYTE, &bytes);
      Bytes msg(size_t(std::max(bytes, 0)));
      MPI_Request rr;
      MPI_Irecv(msg.data(), bytes, MPI_BYTE, 0, kTagWork, MPI_COMM_WORLD, &rr);
      wait(rr, "the server's tiles");
      WireReader r(msg);
      const uint32_t give = r.get<uint32_t>();
      if (give == 0) return 0;
      if (give > want) stop_job(fmt::format("{}: the server sent {} tiles, {} were asked for", who(rank_), give, want), 3);
      std::vector<std::pair<uint64_t, std::span<const std::byte>>> items(give);
      for (auto& [t, in] : items) {
        t = r.get<uint64_t>();
        in = r.get_bytes();
      }
      results.assign(give, {});
      tbb::parallel_for(uint32_t(0), give, [&](uint32_t k) {
        results[k] = {items[k].first, work(size_t(items[k].first), items[k].second)};
      }, tbb::simple_partitioner());
    }
  }

  int rank_, size_;
  std::vector<std::string> hosts_;
  FarmStats stats_;
};

}  // namespace

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "MPI_LOCALNRANKS"})
    if (std::getenv(v)) return true;
  return false;
}

MpiSession::MpiSession(int& argc, char**& argv) {
  int provided = 0;
  // Serialized: one thread at a time (the viewer's render thread, not the main thread, drives the farm)
  MPI_Init_thread(&argc, &argv, MPI_THREAD_SERIALIZED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  if (provided < MPI_THREAD_SERIALIZED)
    stop_job("this MPI library does not allow MPI calls from a thread other than the main one (MPI_THREAD_SERIALIZED)", 2);
  char name[MPI_MAX_PROCESSOR_NAME] = {};
  int len = 0;
  MPI_Get_processor_name(name, &len);
  host_ = std::string(name, size_t(std::max(len, 0)));
  // Every rank's host name, for messages
  std::vector<char> all(size_t(size_) * MPI_MAX_PROCESSOR_NAME, 0);
  MPI_Allgather(name, MPI_MAX_PROCESSOR_NAME, MPI_CHAR, all.data(), MPI_MAX_PROCESSOR_NAME, MPI_CHAR, MPI_COMM_WORLD);
  std::vector<std::string> hosts;
  for (int r = 0; r < size_; ++r) hosts.emplace_back(all.data() + size_t(r) * MPI_MAX_PROCESSOR_NAME);
  farm_ = std::make_unique<MpiFarm>(rank_, size_, std::move(hosts));
  if (rank_ == 0 && size_ > 1) std::signal(SIGTERM, on_terminate);
  // Workers print nothing (every rank would repeat rank 0's warnings and results); a line that stops
  // the job still reaches the terminal through the original stderr
  if (rank_ > 0) {
    std::fflush(stdout);
    std::fflush(stderr);
    g_error_fd = ::dup(STDERR_FILENO);
    const int null = ::open("/dev/null", O_WRONLY);
    if (null >= 0) {
      ::dup2(null, STDOUT_FILENO);
      ::dup2(null, STDERR_FILENO);
      ::close(null);
    }
  }
}

MpiSession::~MpiSession() { MPI_Finalize(); }

void MpiSession::set(const MpiSettings& s) { static_cast<MpiFarm&>(*farm_).timeout = s.timeout_seconds; }

std::string MpiSession::mismatch(const std::string& what, const std::string& key) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : key) h = mix64(h ^ c);
  std::vector<uint64_t> all(size_t(size_), 0);
  MPI_Gather(&h, 1, MPI_UINT64_T, all.data(), 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
  Bytes message;
  if (rank_ == 0)
    for (int r = 1; r < size_; ++r)
      if (all[size_t(r)] != all[0]) {
        const std::string m = fmt::format("{} differs between {} and {}: every rank must run the same build on the same "
                                          "scene with the same options (docs/DISTRIBUTED.md)",
                                          what, static_cast<MpiFarm&>(*farm_).who(0), static_cast<MpiFarm&>(*farm_).who(r));
        const auto* p = reinterpret_cast<const std::byte*>(m.data());
        message.assign(p, p + m.size());
        break;
      }
  farm_->broadcast(message);
  return std::string(reinterpret_cast<const char*>(message.data()), message.size());
}

void MpiSession::abort(const std::string& message, int code) { stop_job(message, code); }

}  // namespace candela
