// What every Toehold service main shares: common flags, logging, the DDS
// participant, the shutdown guard, service_status heartbeats and the
// waitset loop. A main builds its library object, its readers and writers,
// and hands a handler to Run().
#pragma once

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "toehold/dds/dds.hpp"
#include "toehold/services/robot_messages.hpp"
#include "toehold/services/tick.hpp"
#include "toehold/services/topics.hpp"

namespace toehold::services {

struct CommonOptions {
  std::optional<long> domain;
  std::string log_level = "info";
  bool realtime = false;
  double heartbeat_s = 0.5;
  int rt_priority = 0;  // SCHED_FIFO priority of the service and its DDS threads; 0: normal scheduling
  int cpu = -1;         // pin to this CPU; -1: any
};

// --domain, --log-level, --realtime, --heartbeat, --rt-priority, --cpu.
void AddCommonOptions(CLI::App& app, CommonOptions& options);

// deploy/launch marks a service it started again after a death:
// TOEHOLD_RESTART=<n>, its n-th start after one. 0 when unset (a first
// start); set but not a positive number: 1 (a restart all the same).
int RestartNumber();

// spdlog default logger for the service: "[time] [level] message" on stderr
// (the launcher prefixes the service name).
void SetUpLogging(const std::string& service, const std::string& level);

// What the platform offers a control loop, as asked (before the DDS
// participant exists, so its threads inherit it): CPU affinity, SCHED_FIFO
// at rt_priority, and with it all memory locked (mlockall, no page fault on
// the hot path). What is not permitted gets one clear warning and the
// service runs on with normal scheduling. Returns what took effect.
std::string ApplyScheduling(const CommonOptions& options);

// Wraps a main: parses nothing, catches what escapes and turns it into a
// clear message and an exit code (2 configuration/input, 3 DDS, 4 other).
int GuardedMain(const std::string& service, const std::function<int()>& body);

class ServiceNode {
 public:
  static constexpr dds_attach_t kShutdownToken = 0;

  ServiceNode(std::string name, const CommonOptions& options);
  ~ServiceNode();
  ServiceNode(const ServiceNode&) = delete;
  ServiceNode& operator=(const ServiceNode&) = delete;

  const std::string& name() const { return name_; }
  dds::Participant& participant() { return participant_; }
  TimeMode mode() const { return mode_; }
  dds::WaitSet& waitset() { return waitset_; }

  // Tokens for AttachReader must be > 0 (0 is the shutdown guard).
  void Attach(const dds::RawReader& reader, dds_attach_t token) { waitset_.AttachReader(reader, token); }

  void SetState(toehold_msg_ServiceState state, const std::string& detail);
  toehold_msg_ServiceState state() const { return status_.state; }
  void NoteTick(uint64_t tick) { status_.last_tick = tick; }
  void CountOverrun() { ++status_.overruns; }
  // The count a library object keeps (the recorder's dropped samples).
  void SetOverruns(uint64_t n) { status_.overruns = n; }
  void CountRejected(uint64_t n = 1) { status_.rejected_inputs += n; }
  // The count a library step keeps (EstimatorStep::rejected() and the like).
  void SetRejected(uint64_t n) { status_.rejected_inputs = n; }
  uint64_t rejected_inputs() const { return status_.rejected_inputs; }
  void PublishStatus();

  // Blocks on the waitset until shutdown or Stop(); calls on_ready(token) for
  // each triggered reader, after_wait() after every wake-up (data or
  // timeout), and publishes a heartbeat every heartbeat period. `max_wait`
  // (if > 0 and shorter than the heartbeat) bounds each wait; `next_wait`,
  // if set, is asked for it before every wait. Exceptions propagate (the
  // main decides what is fatal).
  void Run(const std::function<void(dds_attach_t)>& on_ready, const std::function<void()>& after_wait = {},
           const std::function<std::chrono::nanoseconds()>& next_wait = {});
  // Ends Run() after the current wake-up (e.g. the scenario's end).
  void Stop() { stop_ = true; }

 private:
  std::string name_;
  TimeMode mode_;
  std::chrono::nanoseconds heartbeat_;
  std::string scheduling_;  // ApplyScheduling's, before the participant
  dds::Participant participant_;
  dds::GuardCondition shutdown_guard_;
  dds::WaitSet waitset_;
  dds::Topic status_topic_;
  dds::Writer<toehold_msg_ServiceStatus> status_writer_;
  toehold_msg_ServiceStatus status_{};
  std::chrono::steady_clock::time_point last_heartbeat_{};
  bool stop_ = false;
};

// A reader of a per-tick stream that takes its source's samples only
// (StreamSource): another writer's are refused, counted and logged
// rate-limited with what was expected and what was got.
template <class T>
class SourceReader {
 public:
  SourceReader(const dds::Participant& participant, const dds::Topic& topic)
      : reader_(participant, topic), refused_(topic.name() + " refused") {}
  // Takes the oldest sample of the source; false when none is left.
  bool Take(T& out) {
    dds_sample_info_t info;
    while (reader_.Take(out, &info)) {
      if (source_.Admit(info.publication_handle, [&](uint64_t w) { return reader_.IsMatched(w); })) return true;
      refused_.Report(source_.Reason(info.publication_handle));
    }
    return false;
  }
  const dds::Reader<T>& reader() const { return reader_; }
  uint64_t refused() const { return refused_.total(); }
  // True once after Take gave the first sample of a new source (the one
  // before it gone: restarted upstream). The caller starts its step again
  // as at start-up and writes its output on a new writer, so the services
  // downstream see a new source in turn and do the same.
  bool NewSource() {
    if (source_.changes() == seen_changes_) return false;
    seen_changes_ = source_.changes();
    spdlog::warn(
        "{}: a new source (the one before it is gone: it restarted): starting again as at start-up, the "
        "output on a new writer",
        reader_.topic_name());
    return true;
  }

 private:
  dds::Reader<T> reader_;
  StreamSource source_;
  uint64_t seen_changes_ = 0;
  RateLimitedWarning refused_;
};

// A service's step that starts again as at start-up when its input's source
// changes (SourceReader::NewSource): `make` builds it (at construction and on
// each Restart), and the refusals of the steps before it stay counted.
template <class Step>
class RestartableStep {
 public:
  explicit RestartableStep(std::function<void(std::optional<Step>&)> make) : make_(std::move(make)) { make_(step_); }
  Step* operator->() { return &*step_; }
  const Step* operator->() const { return &*step_; }
  void Restart() {
    rejected_before_ += step_->rejected();
    make_(step_);
  }
  uint64_t rejected() const { return rejected_before_ + step_->rejected(); }

 private:
  std::function<void(std::optional<Step>&)> make_;
  std::optional<Step> step_;
  uint64_t rejected_before_ = 0;
};

// Before a service's first sample on its per-tick topic: wait (at most
// `timeout_s`) until `readers` readers have matched its writer, once. The
// lockstep QoS is volatile, so a reader the writer has not matched yet never
// gets what went before; at start-up the chain's endpoints match in any
// order (seen: a pipelined stack stalled for good when the first
// planner_reference went out before the controller's reader had matched).
// 0 readers: no wait. A timeout is logged and the service goes on. Called
// before every sample, it allocates nothing once it has waited (`topic`
// stays a C string: a std::string of a longer name would be built per tick).
template <class T>
void WaitForReadersOnce(const dds::Writer<T>& writer, uint32_t readers, bool& waited, const char* topic,
                        double timeout_s = 10) {
  if (waited) return;
  waited = true;
  if (readers == 0) return;
  if (!writer.WaitForSubscribers(readers, std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1e3)))) {
    spdlog::warn("{}: expected {} readers within {:.0f} s before the first sample, got {}; sending anyway", topic,
                 readers, timeout_s, writer.MatchedSubscriptions());
  }
}

// Copies a string into a fixed IDL char array, truncating and terminating.
template <size_t N>
void CopyString(char (&dst)[N], std::string_view src) {
  const size_t n = src.size() < N - 1 ? src.size() : N - 1;
  for (size_t i = 0; i < n; ++i) dst[i] = src[i];
  for (size_t i = n; i < N; ++i) dst[i] = '\0';
}

}  // namespace toehold::services
