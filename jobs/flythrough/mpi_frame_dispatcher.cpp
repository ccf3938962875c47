// SPDX-License-Identifier: Apache-2.0
#include "jobs/flythrough/mpi_frame_dispatcher.h"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/util/exit_status.h"
#include "jobs/flythrough/progress.h"

namespace xmpvo {

namespace {

using nlohmann::json;
using nlohmann::ordered_json;

constexpr int kTagRequest = 1;  // rank N -> 0: JSON {"records": [...][, "final": RankInfo]}
constexpr int kTagBatch = 2;    // 0 -> rank N: uint32 frame indices, none when done

// Waits without spinning. Open MPI's blocking calls busy-poll a core until they complete,
// which would take it from the frames: from rank 0's renderer while its server thread waits
// for requests, from every rank sharing a node while one waits for the slowest at the end.
// Polls start every 20 us and back off to every 1 ms: a negligible share of a core, and
// short next to a frame (docs/design-notes.md).
class Backoff {
 public:
  void Pause() {
    std::this_thread::sleep_for(delay_);
    delay_ = std::min(delay_ * 2, std::chrono::microseconds(1000));
  }

 private:
  std::chrono::microseconds delay_{20};
};

const char* ThreadLevelName(int level) {
  switch (level) {
    case MPI_THREAD_SINGLE:
      return "MPI_THREAD_SINGLE";
    case MPI_THREAD_FUNNELED:
      return "MPI_THREAD_FUNNELED";
    case MPI_THREAD_SERIALIZED:
      return "MPI_THREAD_SERIALIZED";
    default:
      return "MPI_THREAD_MULTIPLE";
  }
}

class MpiFrameDispatcher final : public FrameDispatcher {
 public:
  MpiFrameDispatcher() {
    int rank = 0, size = 1, local = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    MPI_Comm node;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank, MPI_INFO_NULL, &node);
    MPI_Comm_size(node, &local);
    MPI_Comm_free(&node);
    rank_ = uint32_t(rank);
    ranks_ = uint32_t(size);
    local_ = uint32_t(local);
  }

  ~MpiFrameDispatcher() override {
    // Only an error path leaves the server running; its peers cannot be finished cleanly.
    if (server_.joinable()) Abort(kExitInternal);
    MPI_Finalize();
  }

  uint32_t rank() const override { return rank_; }
  uint32_t ranks() const override { return ranks_; }
  uint32_t ranks_on_node() const override { return local_; }

  Status Agree(const Status& local) override {
    int mine = local.ok() ? INT_MAX : int(rank_);
    int first = INT_MAX;
    MPI_Request r;
    Call([&] { MPI_Iallreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD, &r); });
    Await(&r);
    if (first == INT_MAX) return Status::Ok();
    std::string text = int(rank_) == first ? local.message() : std::string();
    BcastString(&text, first);
    // Rank 0 prints the agreed error; a rank that failed differently says so itself.
    if (!local.ok() && int(rank_) != first && local.message() != text)
      std::fprintf(stderr, "xmpvo: error: rank %u: %s\n", rank_, local.message().c_str());
    return Status::Error(first == 0 ? text : "rank " + std::to_string(first) + ": " + text);
  }

  void ShareTodo(std::vector<uint32_t>* todo) override {
    unsigned long long n = todo->size();
    Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0);
    todo->resize(size_t(n));
    if (n) Bcast(todo->data(), int(n), MPI_UINT32_T, 0);
  }

  void Start(const std::vector<uint32_t>& todo, uint32_t frames_in_flight,
             RemoteRecord on_remote) override {
    frames_in_flight_ = std::max(1u, frames_in_flight);
    on_remote_ = std::move(on_remote);
    if (rank_ != 0) return;
    {
      std::lock_guard<std::mutex> lock(pool_mutex_);
      pool_ = todo;
      next_ = 0;
    }
    summaries_.assign(ranks_, RankInfo());
    if (ranks_ > 1) server_ = std::thread([this] { Serve(); });
  }

  bool Next(uint32_t* index) override {
    if (rank_ == 0) {
      std::lock_guard<std::mutex> lock(pool_mutex_);
      if (next_ >= pool_.size()) return false;
      *index = pool_[next_++];
      return true;
    }
    std::lock_guard<std::mutex> lock(batch_mutex_);
    if (batch_next_ >= batch_.size() && !exhausted_) {
      SendToRankZero(TakePending(), nullptr);
      MPI_Message msg;
      const MPI_Status st = Probe(0, kTagBatch, &msg);
      int n = 0;
      Call([&] { MPI_Get_count(&st, MPI_UINT32_T, &n); });
      batch_.assign(size_t(n), 0);
      Call([&] { MPI_Mrecv(batch_.data(), n, MPI_UINT32_T, &msg, MPI_STATUS_IGNORE); });
      batch_next_ = 0;
      exhausted_ = n == 0;
    }
    if (batch_next_ >= batch_.size()) return false;
    *index = batch_[batch_next_++];
    return true;
  }

  void Finished(const FrameRecord& record) override {
    if (rank_ == 0) return;  // RunFlythrough keeps rank 0's own records
    std::lock_guard<std::mutex> lock(pending_mutex_);
    pending_.push_back(FrameRecordJson(record));
  }

  std::vector<RankInfo> Finish(const RankInfo& mine) override {
    if (rank_ != 0) {
      SendToRankZero(TakePending(), &mine);
      return {};
    }
    if (server_.joinable()) server_.join();
    if (!server_error_.empty()) {
      std::fprintf(stderr, "xmpvo: internal error: %s\n", server_error_.c_str());
      Abort(kExitInternal);
    }
    summaries_.resize(ranks_);
    summaries_[0] = mine;
    return summaries_;
  }

  int AgreeOnExit(int status) override {
    Bcast(&status, 1, MPI_INT, 0);
    return status;
  }

  void Abort(int status) override {
    // Without the mutex: whatever another thread is doing in MPI, this ends it.
    std::fflush(stdout);
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, status);
  }

 private:
  ordered_json TakePending() {
    std::lock_guard<std::mutex> lock(pending_mutex_);
    ordered_json records = ordered_json::array();
    for (ordered_json& r : pending_) records.push_back(std::move(r));
    pending_.clear();
    return records;
  }

  void SendToRankZero(ordered_json records, const RankInfo* final_info) {
    ordered_json message;
    message["records"] = std::move(records);
    if (final_info) message["final"] = RankInfoJson(*final_info);
    const std::string text = message.dump();
    Send(text.data(), int(text.size()), MPI_CHAR, 0, kTagRequest);
  }

  // One MPI call under the mutex.
  template <class F>
  void Call(F&& f) {
    std::lock_guard<std::mutex> lock(mpi_);
    f();
  }

  // Until `r` completes, polling (Backoff) with the mutex released in between.
  void Await(MPI_Request* r) {
    Backoff backoff;
    for (;;) {
      int done = 0;
      Call([&] { MPI_Test(r, &done, MPI_STATUS_IGNORE); });
      if (done) return;
      backoff.Pause();
    }
  }

  // Until a message from `source` with `tag` is there; `msg` then receives it (MPI_Mrecv).
  MPI_Status Probe(int source, int tag, MPI_Message* msg) {
    Backoff backoff;
    for (;;) {
      int found = 0;
      MPI_Status st;
      Call([&] { MPI_Improbe(source, tag, MPI_COMM_WORLD, &found, msg, &st); });
      if (found) return st;
      backoff.Pause();
    }
  }

  void Send(const void* data, int count, MPI_Datatype type, int dest, int tag) {
    MPI_Request r;
    Call([&] { MPI_Isend(data, count, type, dest, tag, MPI_COMM_WORLD, &r); });
    Await(&r);
  }

  void Bcast(void* data, int count, MPI_Datatype type, int root) {
    MPI_Request r;
    Call([&] { MPI_Ibcast(data, count, type, root, MPI_COMM_WORLD, &r); });
    Await(&r);
  }

  void BcastString(std::string* s, int root) {
    unsigned long long n = s->size();
    Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, root);
    s->resize(size_t(n));
    if (n) Bcast(s->data(), int(n), MPI_CHAR, root);
  }

  // Guided: large batches first, single frames at the end.
  std::vector<uint32_t> TakeBatch() {
    std::lock_guard<std::mutex> lock(pool_mutex_);
    if (InterruptGuard::Requested()) return {};
    const size_t remaining = pool_.size() - next_;
    const size_t n = std::min(
        remaining, std::max<size_t>(1, remaining / (2 * size_t(ranks_) * frames_in_flight_)));
    std::vector<uint32_t> batch(pool_.begin() + ptrdiff_t(next_),
                                pool_.begin() + ptrdiff_t(next_ + n));
    next_ += n;
    return batch;
  }

  // Rank 0's server thread: until every other rank has sent its final message.
  void Serve() {
    uint32_t finals = 0;
    while (finals + 1 < ranks_) {
      MPI_Message msg;
      const MPI_Status st = Probe(MPI_ANY_SOURCE, kTagRequest, &msg);
      const int source = st.MPI_SOURCE;
      int n = 0;
      Call([&] { MPI_Get_count(&st, MPI_CHAR, &n); });
      std::string text(size_t(n), '\0');
      Call([&] { MPI_Mrecv(text.data(), n, MPI_CHAR, &msg, MPI_STATUS_IGNORE); });
      const std::string from = "message from rank " + std::to_string(source);
      const json message = json::parse(text, nullptr, /*allow_exceptions=*/false);
      if (!message.is_object() || !message.contains("records") || !message["records"].is_array()) {
        server_error_ = from + " is not a request";
        break;  // Finish aborts the job: the sender's frames cannot be accounted for
      }
      for (const json& rj : message["records"]) {
        Result<FrameRecord> r = FrameRecordFromJson(rj, from);
        if (!r.ok()) {
          server_error_ = r.message();
          break;
        }
        on_remote_(std::move(r).value());
      }
      if (!server_error_.empty()) break;
      if (message.contains("final")) {
        Result<RankInfo> info = RankInfoFromJson(message["final"], from);
        if (!info.ok()) {
          server_error_ = info.message();
          break;
        }
        info->rank = uint32_t(source);
        summaries_[size_t(source)] = info.value();
        ++finals;
        continue;
      }
      const std::vector<uint32_t> batch = TakeBatch();
      Send(batch.data(), int(batch.size()), MPI_UINT32_T, source, kTagBatch);
    }
  }

  uint32_t rank_ = 0, ranks_ = 1, local_ = 1;
  uint32_t frames_in_flight_ = 1;
  RemoteRecord on_remote_;
  std::mutex mpi_;  // held by every MPI call (MPI_THREAD_SERIALIZED: one at a time)

  // Rank 0: the pool, shared by its graph and its server thread.
  std::mutex pool_mutex_;
  std::vector<uint32_t> pool_;
  size_t next_ = 0;
  std::thread server_;
  std::string server_error_;         // written by the server, read after the join
  std::vector<RankInfo> summaries_;  // by rank, filled by the server

  // Other ranks: the current batch and the records not yet sent.
  std::mutex batch_mutex_;
  std::vector<uint32_t> batch_;
  size_t batch_next_ = 0;
  bool exhausted_ = false;
  std::mutex pending_mutex_;
  std::vector<ordered_json> pending_;
};

}  // namespace

Result<std::unique_ptr<FrameDispatcher>> MakeMpiFrameDispatcher(const MpiLaunch& launch) {
  int provided = MPI_THREAD_SINGLE;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_MULTIPLE, &provided);
  if (provided < MPI_THREAD_SERIALIZED) {
    MPI_Finalize();
    return Status::Error(std::string("started by an MPI launcher (") + launch.by +
                         " is set), but this MPI library offers only " + ThreadLevelName(provided) +
                         "; xmpvo run needs MPI_THREAD_SERIALIZED or MPI_THREAD_MULTIPLE "
                         "(an MPI built with thread support, e.g. Debian's Open MPI)");
  }
  return std::unique_ptr<FrameDispatcher>(std::make_unique<MpiFrameDispatcher>());
}

}  // namespace xmpvo
