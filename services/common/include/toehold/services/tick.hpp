// Tick discipline shared by the services and toehold-sim (no DDS): which
// input tick is new, repeated or stale, and samples kept by tick.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace toehold::services {

// The stack's control period: one tick of every per-tick topic.
constexpr double kTickPeriodSeconds = 1e-3;
// The pipelined lockstep (toehold-plant --pipeline) applies tick k's
// command on the step k+1 -> k+2: one tick after the state it was computed from.
constexpr double kPipelineActuationDelay = kTickPeriodSeconds;

// The lockstep tick discipline of a service that answers each input tick
// once: a repeated tick (the chain re-sent it for a late joiner) is answered
// again from the cached output, an older one is refused and counted. A tick
// more than max_jump ahead of the last is refused too (kJump: one forged or
// corrupt sample with a huge tick must not make every later one stale),
// unless the source really moved on: ConfirmJump takes the jump after
// kJumpConfirmations increasing ticks in a row, each within max_jump of the
// one before, with no regular tick accepted in between.
//
// Lockstep() is the gate of a lockstep chain, where every tick is answered in
// order and a source never skips one: only last + 1 is new, and a jump is
// never taken (a run of ten consecutive forged ticks would confirm one, and
// every real tick after it would be stale: the chain stalls).
class TickGate {
 public:
  enum class Verdict { kNew, kRepeat, kStale, kJump };
  static constexpr uint64_t kDefaultMaxJump = 1000;  // ticks (1 s at 1 kHz)
  static constexpr int kJumpConfirmations = 10;
  explicit TickGate(uint64_t max_jump = kDefaultMaxJump) : max_jump_(max_jump) {}
  static TickGate Lockstep() {
    TickGate gate(1);
    gate.confirm_jumps_ = false;
    return gate;
  }
  static TickGate For(bool lockstep) { return lockstep ? Lockstep() : TickGate(); }
  Verdict Check(uint64_t tick) const {
    if (!have_) return Verdict::kNew;
    if (tick > last_) return tick - last_ > max_jump_ ? Verdict::kJump : Verdict::kNew;
    return tick == last_ ? Verdict::kRepeat : Verdict::kStale;
  }
  // Call on every kJump; true: take this tick as new (the jump is confirmed).
  bool ConfirmJump(uint64_t tick) {
    if (!confirm_jumps_) return false;
    jumps_ = jumps_ > 0 && tick > jump_last_ && tick - jump_last_ <= max_jump_ ? jumps_ + 1 : 1;
    jump_last_ = tick;
    if (jumps_ < kJumpConfirmations) return false;
    jumps_ = 0;
    return true;
  }
  void Accept(uint64_t tick) {
    have_ = true;
    last_ = tick;
    jumps_ = 0;
  }
  bool have() const { return have_; }
  uint64_t last() const { return last_; }
  std::string StaleReason(uint64_t tick) const {
    return "tick: expected > " + std::to_string(last_) + ", got " + std::to_string(tick) + " (stale or out of order)";
  }
  std::string JumpReason(uint64_t tick) const {
    if (!confirm_jumps_) {
      return "tick: expected " + std::to_string(last_ + 1) + " (lockstep: the next tick), got " + std::to_string(tick) +
             " (ahead: another source or a forged sample)";
    }
    return "tick: expected <= " + std::to_string(last_) + " + " + std::to_string(max_jump_) + ", got " +
           std::to_string(tick) + " (a jump: another source or a forged sample; taken after " +
           std::to_string(kJumpConfirmations) + " consistent ticks)";
  }

 private:
  uint64_t max_jump_;
  bool confirm_jumps_ = true;
  bool have_ = false;
  uint64_t last_ = 0;
  int jumps_ = 0;
  uint64_t jump_last_ = 0;
};

// One writer per stream. Each per-tick topic has one source (robot_state:
// the plant or bridge; estimator_state: the estimator; planner_reference: the
// planner; joint_command: the controller). A second writer on it (a replay,
// another stack on the domain, a forger) must not feed the tick discipline:
// its sample for the next tick takes that tick, however it is refused after
// (the estimator answers an untrusted robot_state with an invalid state for
// its tick, so that a faulty robot does not stall the chain), and a run of
// them walks the gate ahead of the source, whose samples are then stale (two
// forged robot_state samples stalled the fuzz test's stack so). The first writer heard
// becomes the source; another writer's samples are refused while the source
// is still matched; once it is gone the next writer heard takes its place.
// Not authentication: a writer there before the source, or one forging its
// identity, is not stopped (that is DDS Security's). changes() counts the
// sources that took a gone one's place: the robot, the plant or the
// service upstream restarted, and its stream starts again (a plant's at tick 0).
class StreamSource {
 public:
  // `writer`: the sample's publication handle; `matched(source)`: whether
  // the source is still a matched writer. True: the sample may be used.
  template <class Matched>
  bool Admit(uint64_t writer, Matched&& matched) {
    if (have_ && writer != source_ && matched(source_)) return false;
    if (have_ && writer != source_) ++changes_;
    have_ = true;
    source_ = writer;
    return true;
  }
  uint64_t changes() const { return changes_; }
  std::string Reason(uint64_t writer) const {
    return "writer: expected the stream's source " + std::to_string(source_) + ", got " + std::to_string(writer) +
           " (a second writer on the topic: a replay, another stack or a forged sample)";
  }

 private:
  bool have_ = false;
  uint64_t source_ = 0;
  uint64_t changes_ = 0;
};

// Samples kept by tick (header.tick), oldest first, in storage reserved once:
// putting, finding and erasing never allocate. A sample of a tick already
// held replaces it; when full, the oldest goes (or the new one, if older).
template <class T>
class TickBuffer {
 public:
  explicit TickBuffer(size_t capacity) : capacity_(capacity) { items_.reserve(capacity); }
  void Put(const T& sample) {
    auto it = LowerBound(sample.header.tick);
    if (it != items_.end() && it->header.tick == sample.header.tick) {
      *it = sample;
      return;
    }
    if (items_.size() == capacity_) {
      if (it == items_.begin()) return;
      items_.erase(items_.begin());
      it = LowerBound(sample.header.tick);
    }
    items_.insert(it, sample);
  }
  const T* Find(uint64_t tick) const {
    auto it =
        std::lower_bound(items_.begin(), items_.end(), tick, [](const T& a, uint64_t k) { return a.header.tick < k; });
    return it != items_.end() && it->header.tick == tick ? &*it : nullptr;
  }
  void EraseBefore(uint64_t tick) { items_.erase(items_.begin(), LowerBound(tick)); }
  bool empty() const { return items_.empty(); }
  size_t size() const { return items_.size(); }
  const T& oldest() const { return items_.front(); }
  const T& newest() const { return items_.back(); }
  void PopOldest() { items_.erase(items_.begin()); }
  void clear() { items_.clear(); }

 private:
  typename std::vector<T>::iterator LowerBound(uint64_t tick) {
    return std::lower_bound(items_.begin(), items_.end(), tick,
                            [](const T& a, uint64_t k) { return a.header.tick < k; });
  }
  size_t capacity_;
  std::vector<T> items_;
};

// Realtime admission of joint commands at the robot seam. A command must be
// newer than the last admitted one and at most max_age ticks behind the
// robot's own tick (an old command, however newer than the last, is a
// command for a state the robot has left). After safe mode the robot is
// disarmed: torque resumes only after `rearm` admissible commands in a row
// (one valid sample, from a late or a forged writer, does not leave safe
// mode); a refused command restarts the count.
class RealtimeCommandGate {
 public:
  static constexpr uint64_t kDefaultMaxAge = 20;  // ticks (20 ms at 1 kHz)
  static constexpr int kDefaultRearm = 10;
  explicit RealtimeCommandGate(uint64_t max_age = kDefaultMaxAge, int rearm = kDefaultRearm)
      : max_age_(max_age), rearm_(std::max(rearm, 1)) {}
  // The oldest command tick admissible while the robot is at robot_tick.
  uint64_t MinTick(uint64_t robot_tick) const {
    const uint64_t oldest = robot_tick > max_age_ ? robot_tick - max_age_ : 0;
    return have_ ? std::max(oldest, last_ + 1) : oldest;
  }
  std::string Reason(uint64_t tick, uint64_t robot_tick) const {
    return "tick: expected >= " + std::to_string(MinTick(robot_tick)) + " (newer than the last command and at most " +
           std::to_string(max_age_) + " ticks behind the robot's " + std::to_string(robot_tick) + "), got " +
           std::to_string(tick) + " (stale or out of order)";
  }
  // An admissible command (every other check passed): true when it may drive
  // the robot, false while the gate is re-arming.
  bool Admit(uint64_t tick) {
    have_ = true;
    last_ = tick;
    if (!armed_ && ++streak_ >= rearm_) armed_ = true;
    return armed_;
  }
  void Refuse() {
    if (!armed_) streak_ = 0;
  }
  void Disarm() {
    armed_ = false;
    streak_ = 0;
  }
  bool armed() const { return armed_; }
  int streak() const { return streak_; }
  int rearm() const { return rearm_; }

 private:
  uint64_t max_age_;
  int rearm_;
  bool have_ = false, armed_ = false;
  uint64_t last_ = 0;
  int streak_ = 0;
};

// A fault that latches safe mode at the robot seam: once the stack has gone
// silent (a watchdog, in either mode), valid commands alone do not bring
// torque back, an operator's resume must come first (OPERATOR_RESUME:
// someone has looked at the robot). Not required: every trip is forgotten
// at once and commands re-arm the robot as before.
class FaultLatch {
 public:
  explicit FaultLatch(bool required = false) : required_(required) {}
  void Trip(const std::string& why) {
    if (!required_ || latched_) return;
    latched_ = true;
    why_ = why;
    // Built once: the latched ticks that follow report it without allocating.
    detail_ = "latched after '" + why + "': joint damping until an operator resume (toehold-operator --resume)";
  }
  // The operator's resume: true when it released a latch.
  bool Resume() {
    const bool was = latched_;
    latched_ = false;
    return was;
  }
  bool latched() const { return latched_; }
  bool required() const { return required_; }
  const std::string& why() const { return why_; }
  // The SAFE detail while latched: what tripped it and what releases it.
  const std::string& detail() const { return detail_; }

 private:
  bool required_;
  bool latched_ = false;
  std::string why_, detail_;
};

// Latencies on the hot path (state publish -> command receipt): a fixed
// histogram of 1 us bins up to kMaxUs (the last bin takes everything above),
// so adding one never allocates; percentiles to the bin, the maximum exact.
class LatencyHistogram {
 public:
  static constexpr int kMaxUs = 20000;
  void Add(double us) {
    if (!(us >= 0)) us = 0;
    const size_t bin = static_cast<size_t>(std::min(us, static_cast<double>(kMaxUs)));
    ++bins_[bin];
    ++count_;
    max_ = std::max(max_, us);
  }
  uint64_t count() const { return count_; }
  double max_us() const { return max_; }
  // The upper edge of the bin holding the p-quantile (p in [0, 1]), us; 0 when empty.
  double PercentileUs(double p) const {
    if (count_ == 0) return 0;
    const uint64_t rank = std::max<uint64_t>(1, static_cast<uint64_t>(p * static_cast<double>(count_) + 0.999999));
    uint64_t seen = 0;
    for (size_t b = 0; b < bins_.size(); ++b) {
      seen += bins_[b];
      if (seen >= rank)
        return b == kMaxUs ? max_ : std::min(static_cast<double>(b + 1), max_);  // the last bin: above kMaxUs
    }
    return max_;
  }

 private:
  std::array<uint32_t, kMaxUs + 1> bins_{};
  uint64_t count_ = 0;
  double max_ = 0;
};

}  // namespace toehold::services
