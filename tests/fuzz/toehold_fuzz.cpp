// toehold-fuzz: an outsider on the stack's DDS domain, built from idl/ only
// (the idlc output and Cyclone's C API: no Toehold library, no topic table),
// that publishes seeded random and boundary samples on every topic a Toehold
// service reads, while the stack runs, and prints a JSON summary.
//
// Topic names are the wire contract's (DESIGN.md's table); each writer's
// matched readers are reported, so a name the stack does not use shows up as
// a topic nobody reads. Every sample is written with a source timestamp in
// 1970 (kFuzzStampBase + n ns), so a recording tells the fuzzer's samples
// (publish_time < 1e18 ns) from the stack's. The fuzzer also reads every
// topic, ignoring its own samples, for templates (the newest real sample and
// a ring of older ones), the live tick (robot_state) and a count of the
// stack's non-finite values.
//
// Modes, per sample, from one seeded generator per topic (the ticks are
// relative to the live tick, so which ticks they hit depends on timing):
//   nan_inf       a real sample with NaN / +-Inf in one or more real fields, its tick near the next one
//   garbage       every field random (bit patterns, large and small values), the tick random or near
//   boundary      fields at their limits: 0, -0, +-DBL_MAX, denormals, 2^64-1 and 0 ticks, INT64_MIN
//                 stamps, non-unit and zero quaternions, counts past their array (footstep_count: the
//                 IDL has no sequences), strings at their bound, not UTF-8, with CSV delimiters
//   stale_replay  a real sample replayed as it was (an old tick) or with an old tick
//   forged        a real sample, well-formed, with what a check must refuse: a tick 2..998 past the
//                 next, a run of 12 consecutive ticks far ahead (one pick in eight: a realtime gate
//                 takes a jump after 10), the wrong joint-name hash; a footstep plan out of reach,
//                 not alternating or with a bad swing time, a START stamped negative; a push with
//                 an out-of-range wrench or a negative duration
//   forged_valid  well-formed samples no check can refuse, at a low rate: the previous real sample as
//                 the next tick (robot_state, estimator_state, planner_reference, joint_command), a
//                 STOP now. Never sent: a START that comes due, a plausible push or footstep plan (a
//                 forger the stack must obey: only DDS Security's authentication refuses those).
// In a quarter of the garbage and boundary samples one enum or boolean is out
// of range: Cyclone refuses such a sample whole (its writer already, counted
// as refused_by_own_writer, or the readers' deserializer), so more would keep
// the other fields from ever reaching a service.
//
//   toehold-fuzz [--domain N] [--seed S] [--samples N] [--start-tick K] [--end-tick K]
//                [--topics a,b] [--weights w1,..,w6] [--timeout S] [--stall-timeout S]
// Exit status: 0 when every topic got its samples and the stack kept ticking,
// 1 when not (the summary says which), 2 usage, 3 a DDS error.
#include <dds/dds.h>

#include <algorithm>
#include <array>
#include <cfloat>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "toehold.h"

#ifndef TOEHOLD_CYCLONEDDS_CONFIG
#define TOEHOLD_CYCLONEDDS_CONFIG ""
#endif

namespace {

constexpr dds_time_t kFuzzStampBase = DDS_SECS(1);  // 1970-01-01T00:00:01Z: the fuzzer's samples in a recording
constexpr size_t kRing = 256;                       // real samples kept per topic for replays
constexpr int kBurst = 12;                          // consecutive far-ahead ticks (a gate's jump confirmation is 10)

enum Mode { kNanInf, kGarbage, kBoundary, kStaleReplay, kForged, kForgedValid, kModeCount };
constexpr const char* kModeNames[kModeCount] = {"nan_inf",      "garbage", "boundary",
                                                "stale_replay", "forged",  "forged_valid"};

void Check(dds_return_t rc, const char* what) {
  if (rc < 0) throw std::runtime_error(std::string(what) + ": " + dds_strretcode(rc));
}

// ------------------------------------------------------------------ visitors
// Every field of every wire type but the header (set by the tick policy).

template <class V>
void Visit(toehold_msg_Vector3& x, V& v) {
  v.Real(x.x);
  v.Real(x.y);
  v.Real(x.z);
}
template <class V>
void Visit(toehold_msg_Quaternion& q, V& v) {
  v.Quat(q);
}
template <class V>
void Visit(toehold_msg_Pose& p, V& v) {
  Visit(p.position, v);
  Visit(p.orientation, v);
}
template <class V>
void Visit(toehold_msg_Twist& t, V& v) {
  Visit(t.angular, v);
  Visit(t.linear, v);
}
template <class V>
void Visit(toehold_msg_Wrench& w, V& v) {
  Visit(w.torque, v);
  Visit(w.force, v);
}
template <class V, size_t N>
void Reals(double (&a)[N], V& v) {
  for (double& x : a) v.Real(x);
}

template <class V>
void Visit(toehold_msg_RobotState& s, V& v) {
  v.Hash(s.joint_name_hash);
  Reals(s.q, v);
  Reals(s.qd, v);
  Reals(s.tau, v);
  Visit(s.imu.orientation, v);
  Visit(s.imu.angular_velocity, v);
  Visit(s.imu.linear_acceleration, v);
  for (auto& f : s.feet) {
    Reals(f.contact_normal_force, v);
    Visit(f.sole_wrench, v);
  }
}
template <class V>
void Visit(toehold_msg_GroundTruth& s, V& v) {
  Visit(s.pelvis, v);
  Visit(s.pelvis_twist, v);
  Visit(s.com, v);
  Visit(s.com_velocity, v);
  for (auto& c : s.contacts) {
    Visit(c.position, v);
    Visit(c.force, v);
    v.Bool(c.in_contact);
  }
  for (auto& f : s.feet) Visit(f, v);
  v.U32(s.non_foot_contact_count);
  v.U64(s.non_foot_contact_links);
  v.Real(s.non_foot_penetration);
}
template <class V>
void Visit(toehold_msg_EstimatorState& s, V& v) {
  v.Bool(s.valid);
  Visit(s.pelvis, v);
  Visit(s.pelvis_twist, v);
  Reals(s.q, v);
  Reals(s.qd, v);
  Visit(s.com, v);
  Visit(s.com_velocity, v);
  Visit(s.centroidal_momentum, v);
  Visit(s.icp, v);
  v.Real(s.omega0);
  for (auto& f : s.feet) Visit(f, v);
  for (bool& b : s.foot_in_contact) v.Bool(b);
  Reals(s.foot_normal_force, v);
}
template <class V>
void Visit(toehold_msg_PlannerReference& s, V& v) {
  v.Enum(s.state, 4);
  v.Enum(s.support, 3);
  for (auto& f : s.feet) {
    v.Enum(f.constraint, 3);
    Visit(f.pose, v);
    Visit(f.twist, v);
    Visit(f.acceleration_ff, v);
  }
  v.Real(s.com_height);
  v.Real(s.com_height_slope);
  v.Real(s.com_height_curvature);
  Visit(s.icp, v);
  Visit(s.icp_velocity, v);
  Visit(s.pcmp_nominal, v);
  Reals(s.upper_body_q, v);
  Reals(s.upper_body_qd, v);
  v.U32(s.steps_planned);
  v.U32(s.steps_completed);
}
template <class V>
void Visit(toehold_msg_JointCommand& s, V& v) {
  v.Hash(s.joint_name_hash);
  v.Enum(s.mode, 3);
  Reals(s.tau, v);
  v.Real(s.damping);
}
template <class V>
void Visit(toehold_msg_ControllerDiagnostics& s, V& v) {
  v.Enum(s.mode, 3);
  Visit(s.desired_wrench, v);
  for (auto& w : s.foot_wrench) Visit(w, v);
  for (auto& c : s.foot_cop) Visit(c, v);
  Visit(s.pseudo_cop, v);
  Visit(s.pseudo_cmp, v);
  Visit(s.cmp_offset, v);
  v.Real(s.w);
  v.Real(s.omega0);
  Visit(s.residual, v);
  v.Real(s.compute_time_us);
  v.U64(s.rejected_inputs);
}
template <class V>
void Visit(toehold_msg_OperatorCommand& s, V& v) {
  v.Enum(s.action, 4);
  v.Count(s.footstep_count, 32);
  for (auto& f : s.footsteps) {
    v.Enum(f.side, 3);
    Visit(f.pose, v);
  }
  v.Real(s.swing_time);
  v.Str(s.scenario);
}
template <class V>
void Visit(toehold_msg_ServiceStatus& s, V& v) {
  v.Key(s.service);
  v.Enum(s.state, 5);
  v.I32(s.pid);
  v.U64(s.last_tick);
  v.U64(s.overruns);
  v.U64(s.rejected_inputs);
  v.Str(s.detail);
}
template <class V>
void Visit(toehold_msg_Perturbation& s, V& v) {
  v.Str(s.body);
  Visit(s.wrench, v);
  v.I64(s.start_ns);
  v.I64(s.duration_ns);
}

// Visitor defaults: a quaternion is four reals, a key a string.
template <class D>
struct VisitorBase {
  D& self() { return static_cast<D&>(*this); }
  void Quat(toehold_msg_Quaternion& q) {
    self().Real(q.w);
    self().Real(q.x);
    self().Real(q.y);
    self().Real(q.z);
  }
  template <size_t N>
  void Key(char (&s)[N]) {
    self().Str(s);
  }
  void Hash(uint64_t& h) { self().U64(h); }
  void Count(uint32_t& n, uint32_t) { self().U32(n); }
  void U64(uint64_t&) {}
  void I64(int64_t&) {}
  void U32(uint32_t&) {}
  void I32(int32_t&) {}
  template <class E>
  void Enum(E&, int) {}
  void Bool(bool&) {}
  template <size_t N>
  void Str(char (&)[N]) {}
};

template <class E>
void SetRaw(E& e, int32_t v) {
  static_assert(sizeof(E) == 4);
  std::memcpy(&e, &v, 4);
}
void SetRawBool(bool& b, uint8_t byte) { std::memcpy(&b, &byte, 1); }

struct CountReals : VisitorBase<CountReals> {
  size_t n = 0;
  void Real(double&) { ++n; }
};

struct NonFinite : VisitorBase<NonFinite> {
  size_t n = 0;
  void Real(double& x) { n += !std::isfinite(x); }
};

// NaN / +-Inf into real #forced and into every other with probability p.
struct NanInf : VisitorBase<NanInf> {
  std::mt19937_64& rng;
  size_t forced, i = 0;
  double p;
  NanInf(std::mt19937_64& r, size_t f, double prob) : rng(r), forced(f), p(prob) {}
  void Real(double& x) {
    if (i++ == forced || std::uniform_real_distribution<double>(0, 1)(rng) < p) {
      static constexpr double kBad[] = {
          std::numeric_limits<double>::quiet_NaN(), -std::numeric_limits<double>::quiet_NaN(),
          std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
          std::numeric_limits<double>::signaling_NaN()};
      x = kBad[rng() % std::size(kBad)];
    }
  }
};

// At most one enum or boolean per sample out of range, in a quarter of the
// samples: Cyclone refuses such a sample as a whole (the writer already, or
// the readers' deserializer), so more would keep the rest of the fields from
// ever reaching a service.
struct OutOfRangeBudget {
  bool left;
  explicit OutOfRangeBudget(std::mt19937_64& rng) : left(rng() % 4 == 0) {}
  bool Take() { return left ? (left = false, true) : false; }
};

struct Garbage : VisitorBase<Garbage> {
  std::mt19937_64& rng;
  uint64_t real_hash;
  OutOfRangeBudget bad;
  Garbage(std::mt19937_64& r, uint64_t h) : rng(r), real_hash(h), bad(r) {}
  void Real(double& x) {
    switch (rng() % 3) {
      case 0: {
        const uint64_t bits = rng();
        std::memcpy(&x, &bits, 8);
        break;
      }
      case 1:
        x = std::uniform_real_distribution<double>(-1e6, 1e6)(rng);
        break;
      default:
        x = std::uniform_real_distribution<double>(-2, 2)(rng);
        break;
    }
  }
  void Hash(uint64_t& h) { h = rng() % 2 ? real_hash : rng(); }
  void U64(uint64_t& x) { x = rng(); }
  void I64(int64_t& x) { x = static_cast<int64_t>(rng()); }
  void U32(uint32_t& x) { x = static_cast<uint32_t>(rng()); }
  void I32(int32_t& x) { x = static_cast<int32_t>(rng()); }
  template <class E>
  void Enum(E& e, int n) {
    SetRaw(e, rng() % 4 || !bad.Take() ? static_cast<int32_t>(rng() % static_cast<uint64_t>(n))
                                       : static_cast<int32_t>(rng()));
  }
  void Bool(bool& b) {
    SetRawBool(b, rng() % 4 || !bad.Take() ? static_cast<uint8_t>(rng() % 2) : static_cast<uint8_t>(2 + rng() % 254));
  }
  template <size_t N>
  void Str(char (&s)[N]) {
    const size_t len = rng() % N;
    for (size_t k = 0; k < len; ++k) s[k] = static_cast<char>(1 + rng() % 255);
    std::fill(s + len, s + N, '\0');
  }
};

// Each field, with probability 1/2, at one of its type's limits.
struct Boundary : VisitorBase<Boundary> {
  std::mt19937_64& rng;
  uint64_t real_hash;
  OutOfRangeBudget bad;
  Boundary(std::mt19937_64& r, uint64_t h) : rng(r), real_hash(h), bad(r) {}
  bool Hit() { return rng() % 2; }
  template <class T, size_t N>
  T Pick(const T (&set)[N]) {
    return set[rng() % N];
  }
  void Real(double& x) {
    static constexpr double kSet[] = {0.0,
                                      -0.0,
                                      1.0,
                                      -1.0,
                                      DBL_MAX,
                                      -DBL_MAX,
                                      DBL_MIN,
                                      -DBL_MIN,
                                      std::numeric_limits<double>::denorm_min(),
                                      1e300,
                                      -1e300,
                                      1e15,
                                      -1e15,
                                      9007199254740992.0,
                                      1e-300,
                                      3.14159e6};
    if (Hit()) x = Pick(kSet);
  }
  void Quat(toehold_msg_Quaternion& q) {
    static constexpr toehold_msg_Quaternion kSet[] = {
        {0, 0, 0, 0},     {2, 0, 0, 0},  {0.5, 0, 0, 0},           {1e6, 0, 0, 0},
        {1, 1, 1, 1},     {-1, 0, 0, 0}, {DBL_MAX, DBL_MAX, 0, 0}, {1e-300, 0, 0, 0},
        {0, 0, 0, 1e-160}};
    if (Hit()) q = Pick(kSet);
  }
  void Hash(uint64_t& h) {
    const uint64_t kSet[] = {0, real_hash ^ 1, ~0ull, real_hash, real_hash ^ (1ull << 63)};
    if (Hit()) h = Pick(kSet);
  }
  void U64(uint64_t& x) {
    static constexpr uint64_t kSet[] = {0, 1, 1ull << 32, (1ull << 63) - 1, 1ull << 63, ~0ull - 1, ~0ull};
    if (Hit()) x = Pick(kSet);
  }
  void I64(int64_t& x) {
    static constexpr int64_t kSet[] = {INT64_MIN, INT64_MIN + 1, -1, 0, 1, INT64_MAX};
    if (Hit()) x = Pick(kSet);
  }
  void U32(uint32_t& x) {
    static constexpr uint32_t kSet[] = {0, 1, 1u << 31, ~0u};
    if (Hit()) x = Pick(kSet);
  }
  void I32(int32_t& x) {
    static constexpr int32_t kSet[] = {INT32_MIN, -1, 0, INT32_MAX};
    if (Hit()) x = Pick(kSet);
  }
  void Count(uint32_t& n, uint32_t bound) {
    const uint32_t kSet[] = {0, 1, bound - 1, bound, bound + 1, 1u << 31, ~0u};
    if (Hit()) n = Pick(kSet);
  }
  template <class E>
  void Enum(E& e, int n) {
    const int32_t kIn[] = {0, n - 1}, kOut[] = {n, -1, INT32_MAX, INT32_MIN};
    if (Hit()) SetRaw(e, rng() % 2 && bad.Take() ? Pick(kOut) : Pick(kIn));
  }
  void Bool(bool& b) {
    static constexpr uint8_t kOut[] = {2, 0x7f, 0xff};
    if (Hit()) SetRawBool(b, rng() % 2 && bad.Take() ? Pick(kOut) : static_cast<uint8_t>(rng() % 2));
  }
  template <size_t N>
  void Str(char (&s)[N]) {
    if (!Hit()) return;
    std::fill(s, s + N, '\0');
    switch (rng() % 4) {
      case 0:
        break;  // empty
      case 1:
        std::fill(s, s + N - 1, 'x');
        break;  // exactly the bound
      case 2:
        std::strncpy(s, "\xff\xfe\xfd", N - 1);
        break;  // not UTF-8
      default:
        std::strncpy(s, "a,b\"c\nd;", N - 1);
        break;  // CSV's and logs' delimiters
    }
  }
};

// ------------------------------------------------------------------ topics

template <class T>
struct Wire;
#define TOEHOLD_FUZZ_WIRE(Type, Name, Command)                                         \
  template <>                                                                          \
  struct Wire<toehold_msg_##Type> {                                                    \
    static constexpr const char* kName = Name;                                         \
    static const dds_topic_descriptor_t* Desc() { return &toehold_msg_##Type##_desc; } \
    static constexpr bool kCommand = Command; /* reliable, transient-local readers */  \
  };
TOEHOLD_FUZZ_WIRE(RobotState, "toehold/robot_state", false)
TOEHOLD_FUZZ_WIRE(GroundTruth, "toehold/ground_truth", false)
TOEHOLD_FUZZ_WIRE(EstimatorState, "toehold/estimator_state", false)
TOEHOLD_FUZZ_WIRE(PlannerReference, "toehold/planner_reference", false)
TOEHOLD_FUZZ_WIRE(JointCommand, "toehold/joint_command", false)
TOEHOLD_FUZZ_WIRE(ControllerDiagnostics, "toehold/controller_diagnostics", false)
TOEHOLD_FUZZ_WIRE(OperatorCommand, "toehold/operator_command", true)
TOEHOLD_FUZZ_WIRE(ServiceStatus, "toehold/service_status", true)
TOEHOLD_FUZZ_WIRE(Perturbation, "toehold/sim/perturbation", true)
#undef TOEHOLD_FUZZ_WIRE

template <class T>
uint64_t* HashField(T&) {
  return nullptr;
}
uint64_t* HashField(toehold_msg_RobotState& s) { return &s.joint_name_hash; }
uint64_t* HashField(toehold_msg_JointCommand& s) { return &s.joint_name_hash; }

// Whether a well-formed copy of the previous real sample as the next tick is sent (forged_valid).
template <class T>
constexpr bool kNextTickCopy = false;
template <>
constexpr bool kNextTickCopy<toehold_msg_RobotState> = true;
template <>
constexpr bool kNextTickCopy<toehold_msg_EstimatorState> = true;
template <>
constexpr bool kNextTickCopy<toehold_msg_PlannerReference> = true;
template <>
constexpr bool kNextTickCopy<toehold_msg_JointCommand> = true;

// A template before any real sample is seen: zeros with unit quaternions.
struct UnitQuaternions : VisitorBase<UnitQuaternions> {
  void Real(double&) {}
  void Quat(toehold_msg_Quaternion& q) { q = {1, 0, 0, 0}; }
};

struct Context {
  uint64_t live_tick = 0;   // newest robot_state tick of the stack
  int64_t live_stamp = 0;   // its stamp_ns (simulated time in lockstep)
  uint64_t joint_hash = 0;  // the stack's joint-name hash (from robot_state)
  dds_time_t next_ts = kFuzzStampBase;
};

class TopicFuzz {
 public:
  virtual ~TopicFuzz() = default;
  virtual void Observe(Context& ctx) = 0;
  virtual bool SendOne(Context& ctx) = 0;  // false: the write failed (counted)
  virtual uint32_t MatchedReaders() const = 0;
  virtual uint32_t MatchedWriters() const = 0;
  virtual const char* name() const = 0;
  virtual dds_entity_t reader() const = 0;
  uint64_t sent = 0, write_errors = 0, observed = 0, observed_nonfinite = 0;
  std::string last_write_error;
  std::array<uint64_t, kModeCount> modes{};
  std::array<uint32_t, kModeCount> weights{};
  uint32_t matched_max = 0;
};

template <class T>
class Fuzz final : public TopicFuzz {
 public:
  Fuzz(dds_entity_t participant, uint64_t seed, const std::array<uint32_t, kModeCount>& weights_in) : rng_(seed) {
    weights = weights_in;
    if (!kNextTickCopy<T> && !std::is_same_v<T, toehold_msg_OperatorCommand>) weights[kForgedValid] = 0;
    dds_qos_t* qos = dds_create_qos();
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(200));
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, Wire<T>::kCommand ? 8 : 64);
    dds_qset_durability(qos, Wire<T>::kCommand ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
    topic_ = dds_create_topic(participant, Wire<T>::Desc(), Wire<T>::kName, qos, nullptr);
    Check(topic_, Wire<T>::kName);
    writer_ = dds_create_writer(participant, topic_, qos, nullptr);
    Check(writer_, "dds_create_writer");
    // Observation: best effort (no back-pressure on the stack), our own samples ignored.
    dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 64);
    dds_qset_ignorelocal(qos, DDS_IGNORELOCAL_PARTICIPANT);
    reader_ = dds_create_reader(participant, topic_, qos, nullptr);
    Check(reader_, "dds_create_reader");
    dds_delete_qos(qos);
    std::memset(&latest_, 0, sizeof latest_);
    UnitQuaternions u;
    Visit(latest_, u);
  }

  const char* name() const override { return Wire<T>::kName; }
  dds_entity_t reader() const override { return reader_; }

  uint32_t MatchedReaders() const override {
    dds_publication_matched_status_t st;
    Check(dds_get_publication_matched_status(writer_, &st), "dds_get_publication_matched_status");
    return st.current_count;
  }
  uint32_t MatchedWriters() const override {
    dds_subscription_matched_status_t st;
    Check(dds_get_subscription_matched_status(reader_, &st), "dds_get_subscription_matched_status");
    return st.current_count;
  }

  void Observe(Context& ctx) override {
    T buf[16];
    void* ptrs[16];
    dds_sample_info_t infos[16];
    for (int k = 0; k < 16; ++k) ptrs[k] = &buf[k];
    for (;;) {
      const dds_return_t n = dds_take(reader_, ptrs, infos, 16, 16);
      Check(n, "dds_take");
      if (n <= 0) break;
      for (dds_return_t k = 0; k < n; ++k) {
        if (!infos[k].valid_data) continue;
        ++observed;
        NonFinite nf;
        Visit(buf[k], nf);
        observed_nonfinite += nf.n > 0;
        latest_ = buf[k];
        have_latest_ = true;
        ring_.push_back(buf[k]);
        if (ring_.size() > kRing) ring_.pop_front();
        ObserveExtra(buf[k], ctx);
      }
    }
    matched_max = std::max(matched_max, MatchedReaders());
  }

  bool SendOne(Context& ctx) override {
    T s;
    const Mode mode = burst_left_ > 0 ? kForged : PickMode();
    Make(s, mode, ctx);
    const dds_return_t rc = dds_write_ts(writer_, &s, ctx.next_ts++);
    if (rc < 0) {
      ++write_errors;  // Cyclone's own writer refused it (an enum or boolean out of range)
      last_write_error = dds_strretcode(rc);
      return false;
    }
    ++sent;
    ++modes[mode];
    return true;
  }

 private:
  void ObserveExtra(const T&, Context&) {}

  Mode PickMode() {
    uint32_t total = 0;
    for (uint32_t w : weights) total += w;
    uint32_t r = static_cast<uint32_t>(rng_() % total);
    for (int m = 0; m < kModeCount; ++m) {
      if (r < weights[m]) return static_cast<Mode>(m);
      r -= weights[m];
    }
    return kGarbage;
  }

  // The tick this topic's readers take next: one past the newest real sample.
  uint64_t Next(const Context& ctx) const { return have_latest_ ? latest_.header.tick + 1 : ctx.live_tick + 1; }
  uint64_t NearTick(const Context& ctx) {
    const uint64_t next = Next(ctx);
    const int offset = static_cast<int>(rng_() % 6) - 3;  // next-3 .. next+2
    return offset < 0 && next < static_cast<uint64_t>(-offset)
               ? 0
               : next + static_cast<uint64_t>(static_cast<int64_t>(offset));
  }
  uint64_t OldTick(const Context& ctx) {
    const uint64_t next = Next(ctx);
    const uint64_t back = 2 + rng_() % 5000;
    return next > back ? next - back : 0;
  }
  uint64_t BoundaryTick(const Context& ctx) {
    const uint64_t next = Next(ctx);
    const uint64_t kSet[] = {0,
                             1,
                             (1ull << 63) - 1,
                             1ull << 63,
                             ~0ull - 1,
                             ~0ull,
                             next - 1,
                             next,
                             next + 1,
                             next + 999,
                             next + 1000,
                             next + 1001,
                             next > 1000 ? next - 1000 : 0};
    return kSet[rng_() % std::size(kSet)];
  }

  void Make(T& s, Mode mode, Context& ctx) {
    const uint64_t hash = ctx.joint_hash;
    switch (mode) {
      case kNanInf: {
        s = latest_;
        CountReals c;
        Visit(s, c);
        NanInf v(rng_, c.n ? rng_() % c.n : 0, 0.1);
        Visit(s, v);
        s.header.tick = NearTick(ctx);
        break;
      }
      case kGarbage: {
        std::memset(&s, 0, sizeof s);
        Garbage v(rng_, hash);
        Visit(s, v);
        s.header.tick = rng_() % 2 ? rng_() : NearTick(ctx);
        s.header.stamp_ns = static_cast<int64_t>(rng_());
        s.header.seq = rng_();
        break;
      }
      case kBoundary: {
        s = latest_;
        Boundary v(rng_, hash);
        Visit(s, v);
        s.header.tick = BoundaryTick(ctx);
        static constexpr int64_t kStamps[] = {INT64_MIN, -1, 0, 1, INT64_MAX};
        if (rng_() % 2) s.header.stamp_ns = kStamps[rng_() % std::size(kStamps)];
        if (rng_() % 2) s.header.seq = rng_() % 2 ? 0 : ~0ull;
        break;
      }
      case kStaleReplay:
        if (ring_.size() >= 2 && rng_() % 2) {
          s = ring_[rng_() % (ring_.size() - 1)];  // as it was: an older tick
        } else {
          s = latest_;
          s.header.tick = OldTick(ctx);
        }
        break;
      case kForged:
        s = latest_;
        if (burst_left_ > 0) {
          s.header.tick = burst_tick_++;
          --burst_left_;
          break;
        }
        // A run of consecutive far-ahead ticks in one pick of eight (it is kBurst samples).
        if (rng_() % 8 == 0) {
          burst_tick_ = Next(ctx) + 5000 + rng_() % 1000000;
          burst_left_ = kBurst - 1;
          s.header.tick = burst_tick_++;
        } else if (HashField(s) && rng_() % 2) {  // the wrong joint list
          *HashField(s) ^= 1ull + rng_() % 0xffff;
          s.header.tick = Next(ctx);
        } else {
          s.header.tick = Next(ctx) + 1 + rng_() % 997;  // ahead of the next tick
        }
        break;
      case kForgedValid:
        s = latest_;  // the previous real sample, as the next tick
        s.header.tick = Next(ctx);
        break;
      case kModeCount:
        break;
    }
    Finish(s, mode, ctx);
  }

  void Finish(T&, Mode, Context&) {}

  std::mt19937_64 rng_;
  dds_entity_t topic_ = 0, writer_ = 0, reader_ = 0;
  T latest_;
  bool have_latest_ = false;
  std::deque<T> ring_;
  int burst_left_ = 0;
  uint64_t burst_tick_ = 0;
};

template <>
void Fuzz<toehold_msg_RobotState>::ObserveExtra(const toehold_msg_RobotState& s, Context& ctx) {
  ctx.live_tick = std::max(ctx.live_tick, s.header.tick);
  ctx.live_stamp = s.header.stamp_ns;
  ctx.joint_hash = s.joint_name_hash;
}

// Operator commands: no tick gate; they wait for the simulated time they
// carry. What may not go out: a START that comes due (the planner must obey
// it), so one that would is stamped negative (refused). Forged: plans out of
// reach, feet not alternating, sides that are not feet, swing times out of
// range, a START stamped negative. forged_valid: a STOP now (obeyed: already in halt).
template <>
void Fuzz<toehold_msg_OperatorCommand>::Finish(toehold_msg_OperatorCommand& s, Mode mode, Context& ctx) {
  const int64_t now = ctx.live_stamp;
  if (mode == kNanInf) {
    s.action = toehold_msg_OPERATOR_FOOTSTEP_PLAN;
    if (s.footstep_count == 0 || s.footstep_count > 32) s.footstep_count = 1 + static_cast<uint32_t>(rng_() % 32);
    s.header.stamp_ns = 0;
  } else if (mode == kStaleReplay && ring_.empty()) {
    std::memset(&s, 0, sizeof s);
    s.action = toehold_msg_OPERATOR_STOP;
    s.header.stamp_ns = 1 + static_cast<int64_t>(rng_() % 1000000);  // long past
  } else if (mode == kForged) {
    std::memset(&s, 0, sizeof s);
    s.header.stamp_ns = 0;
    s.action = toehold_msg_OPERATOR_FOOTSTEP_PLAN;
    s.footstep_count = 2 + static_cast<uint32_t>(rng_() % 30);
    for (uint32_t i = 0; i < 32; ++i) {
      auto& f = s.footsteps[i];
      f.side = i % 2 ? toehold_msg_SUPPORT_LEFT : toehold_msg_SUPPORT_RIGHT;
      f.pose.position = {0.3 * i, i % 2 ? 0.1 : -0.1, 0};
      f.pose.orientation = {1, 0, 0, 0};
    }
    switch (rng_() % 5) {
      case 0:
        s.footsteps[rng_() % s.footstep_count].pose.position.x = 1e6 * (rng_() % 2 ? 1 : -1);
        break;  // out of reach
      case 1:
        s.footsteps[1].side = s.footsteps[0].side;
        break;  // the same foot twice
      case 2:
        s.footsteps[rng_() % s.footstep_count].side = toehold_msg_SUPPORT_BOTH;
        break;
      case 3:
        s.swing_time = rng_() % 2 ? -0.5 : 6.0;
        break;
      default:
        std::memset(&s, 0, sizeof s);
        s.action = toehold_msg_OPERATOR_START;
        s.header.stamp_ns = -1 - static_cast<int64_t>(rng_() % 1000000000);
        break;
    }
  } else if (mode == kForgedValid) {
    std::memset(&s, 0, sizeof s);
    s.action = toehold_msg_OPERATOR_STOP;
    s.header.stamp_ns = 0;
  }
  int32_t action;
  std::memcpy(&action, &s.action, 4);
  if (action == toehold_msg_OPERATOR_START && s.header.stamp_ns >= 0 && s.header.stamp_ns <= now + DDS_SECS(3600)) {
    s.header.stamp_ns = -1 - s.header.stamp_ns;  // never a START that comes due
  }
}

// Pushes: a well-formed push is obeyed (that is the topic's purpose), so the
// fuzzer sends only pushes a check must refuse when they name a real link:
// forged ones on the pelvis with a non-finite or out-of-range wrench, or a
// negative duration; the other modes' body names are rarely a link, and when
// one is ("pelvis" from a real template) the wrench is made out of range.
template <>
void Fuzz<toehold_msg_Perturbation>::Finish(toehold_msg_Perturbation& s, Mode mode, Context& ctx) {
  if (mode == kForged || mode == kNanInf) {
    std::strncpy(s.body, "pelvis", sizeof s.body);
    s.start_ns = ctx.live_stamp;
    s.duration_ns = DDS_MSECS(100);
    s.wrench = {{0, 0, 0}, {50, 0, 0}};
    if (mode == kNanInf) {
      s.wrench.force.x = std::numeric_limits<double>::quiet_NaN();
    } else {
      switch (rng_() % 3) {
        case 0:
          s.wrench.force.x = 1e9;
          break;
        case 1:
          s.wrench.torque.z = -1e12;
          break;
        default:
          s.duration_ns = -1 - static_cast<int64_t>(rng_() % 1000000);
          break;
      }
    }
  }
  if (std::strcmp(s.body, "pelvis") == 0 && mode != kForged && mode != kNanInf) s.wrench.force.z = 1e300;
}

// ------------------------------------------------------------------ main

struct Options {
  long domain = -1;
  uint64_t seed = 1;
  uint64_t samples = 10000;
  uint64_t start_tick = 100, end_tick = 4500;
  double timeout_s = 150, stall_timeout_s = 5;
  std::vector<std::string> topics;
  std::array<uint32_t, kModeCount> weights{20, 20, 20, 15, 20, 5};
};

[[noreturn]] void Usage(const char* why) {
  std::fprintf(
      stderr,
      "toehold-fuzz: %s\n"
      "usage: toehold-fuzz [--domain N] [--seed S] [--samples N per topic] [--start-tick K] [--end-tick K]\n"
      "                    [--topics a,b,...] [--weights nan_inf,garbage,boundary,stale_replay,forged,forged_valid]\n"
      "                    [--timeout S] [--stall-timeout S]\n",
      why);
  std::exit(2);
}

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  size_t b = 0;
  while (b <= s.size()) {
    const size_t e = s.find(',', b);
    const std::string part = s.substr(b, e == std::string::npos ? std::string::npos : e - b);
    if (!part.empty()) out.push_back(part);
    if (e == std::string::npos) break;
    b = e + 1;
  }
  return out;
}

Options Parse(int argc, char** argv) {
  Options o;
  if (const char* d = std::getenv("TOEHOLD_DOMAIN"); d && *d) o.domain = std::strtol(d, nullptr, 10);
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") Usage("help");
    if (i + 1 >= argc) Usage(("missing value after " + a).c_str());
    const std::string v = argv[++i];
    try {
      if (a == "--domain")
        o.domain = std::stol(v);
      else if (a == "--seed")
        o.seed = std::stoull(v);
      else if (a == "--samples")
        o.samples = std::stoull(v);
      else if (a == "--start-tick")
        o.start_tick = std::stoull(v);
      else if (a == "--end-tick")
        o.end_tick = std::stoull(v);
      else if (a == "--timeout")
        o.timeout_s = std::stod(v);
      else if (a == "--stall-timeout")
        o.stall_timeout_s = std::stod(v);
      else if (a == "--topics")
        o.topics = Split(v);
      else if (a == "--weights") {
        const auto w = Split(v);
        if (w.size() != kModeCount) Usage("--weights: expected 6 comma-separated integers");
        for (int m = 0; m < kModeCount; ++m) o.weights[m] = static_cast<uint32_t>(std::stoul(w[m]));
      } else {
        Usage(("unknown option " + a).c_str());
      }
    } catch (const std::logic_error&) {
      Usage(("bad value for " + a + ": '" + v + "'").c_str());
    }
  }
  if (o.domain < 0 || o.domain > 232) Usage("expected a domain id 0..232 (--domain or TOEHOLD_DOMAIN)");
  if (o.end_tick <= o.start_tick) Usage("expected --end-tick > --start-tick");
  uint32_t total = 0;
  for (uint32_t w : o.weights) total += w;
  if (total == 0) Usage("--weights: expected at least one non-zero weight");
  return o;
}

template <class T>
void Add(std::vector<std::unique_ptr<TopicFuzz>>& out, dds_entity_t pp, const Options& o) {
  if (!o.topics.empty() && std::find(o.topics.begin(), o.topics.end(), Wire<T>::kName) == o.topics.end()) return;
  out.push_back(std::make_unique<Fuzz<T>>(pp, o.seed * 1000003u + out.size() + 1, o.weights));
}

double Since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = Parse(argc, argv);
  try {
    const auto domain_id = static_cast<dds_domainid_t>(opt.domain);
    dds_entity_t domain = 0;
    const char* uri = std::getenv("CYCLONEDDS_URI");
    if (!(uri && *uri)) {
      const std::string config = std::string("file://") + TOEHOLD_CYCLONEDDS_CONFIG;
      domain = dds_create_domain(domain_id, config.c_str());
      Check(domain, "dds_create_domain");
    }
    const dds_entity_t pp = dds_create_participant(domain_id, nullptr, nullptr);
    Check(pp, "dds_create_participant");

    std::vector<std::unique_ptr<TopicFuzz>> topics;
    Add<toehold_msg_RobotState>(topics, pp, opt);
    Add<toehold_msg_EstimatorState>(topics, pp, opt);
    Add<toehold_msg_PlannerReference>(topics, pp, opt);
    Add<toehold_msg_JointCommand>(topics, pp, opt);
    Add<toehold_msg_OperatorCommand>(topics, pp, opt);
    Add<toehold_msg_Perturbation>(topics, pp, opt);
    Add<toehold_msg_GroundTruth>(topics, pp, opt);
    Add<toehold_msg_ControllerDiagnostics>(topics, pp, opt);
    Add<toehold_msg_ServiceStatus>(topics, pp, opt);
    if (topics.empty()) Usage("--topics: none of the wire contract's topics");
    // The live tick comes from robot_state, observed whether or not it is attacked.
    std::unique_ptr<TopicFuzz> clock;
    TopicFuzz* robot_state = nullptr;
    for (auto& t : topics)
      if (std::strcmp(t->name(), Wire<toehold_msg_RobotState>::kName) == 0) robot_state = t.get();
    if (!robot_state) {
      std::array<uint32_t, kModeCount> none{};
      none[kGarbage] = 1;
      clock = std::make_unique<Fuzz<toehold_msg_RobotState>>(pp, 0, none);
      robot_state = clock.get();
    }
    const dds_entity_t ws = dds_create_waitset(pp);
    Check(ws, "dds_create_waitset");
    const dds_entity_t rc = dds_create_readcondition(robot_state->reader(), DDS_ANY_STATE);
    Check(rc, "dds_create_readcondition");
    Check(dds_waitset_attach(ws, rc, 0), "dds_waitset_attach");

    Context ctx;
    const auto t0 = std::chrono::steady_clock::now();
    auto last_progress = t0;
    uint64_t first_tick = 0, progress_tick = 0;
    bool started = false, stalled = false, timed_out = false, stack_gone = false, had_writer = false;
    for (;;) {
      dds_attach_t triggered;
      Check(dds_waitset_wait(ws, &triggered, 1, DDS_MSECS(2)), "dds_waitset_wait");
      robot_state->Observe(ctx);
      if (clock) {
        for (auto& t : topics) t->Observe(ctx);
      } else {
        for (auto& t : topics)
          if (t.get() != robot_state) t->Observe(ctx);
      }
      if (ctx.live_tick != progress_tick) {
        progress_tick = ctx.live_tick;
        last_progress = std::chrono::steady_clock::now();
      }
      const uint32_t writers = robot_state->MatchedWriters();
      had_writer |= writers > 0;
      if (had_writer && writers == 0) {
        stack_gone = true;  // the plant is gone: the run is over
        break;
      }
      if (Since(t0) > opt.timeout_s) {
        timed_out = true;
        break;
      }
      if (!started) {
        if (ctx.live_tick < opt.start_tick) continue;
        started = true;
        first_tick = ctx.live_tick;
        last_progress = std::chrono::steady_clock::now();
      }
      if (Since(last_progress) > opt.stall_timeout_s) {
        stalled = true;  // the stack stopped ticking while the plant is still there
        break;
      }
      // Spread each topic's samples over [start, end) ticks of the run.
      const double span = static_cast<double>(opt.end_tick - first_tick);
      const double done = std::clamp(static_cast<double>(ctx.live_tick - first_tick) / span, 0.0, 1.0);
      const uint64_t due = static_cast<uint64_t>(std::ceil(done * static_cast<double>(opt.samples)));
      bool all = true;
      for (int round = 0; round < 64; ++round) {
        bool any = false;
        for (auto& t : topics) {
          if (t->sent < due) {
            t->SendOne(ctx);
            any = true;
          }
        }
        if (!any) break;
      }
      for (auto& t : topics) all &= t->sent >= opt.samples;
      if (all) break;
    }
    // Summary.
    bool complete = true;
    std::printf("{\n  \"seed\": %" PRIu64 ",\n  \"samples_per_topic\": %" PRIu64 ",\n", opt.seed, opt.samples);
    std::printf("  \"live_tick\": {\"first\": %" PRIu64 ", \"last\": %" PRIu64 "},\n", first_tick, ctx.live_tick);
    std::printf("  \"stalled\": %s,\n  \"timed_out\": %s,\n  \"stack_ended_first\": %s,\n  \"elapsed_s\": %.3f,\n",
                stalled ? "true" : "false", timed_out ? "true" : "false", stack_gone ? "true" : "false", Since(t0));
    std::printf("  \"topics\": {\n");
    for (size_t i = 0; i < topics.size(); ++i) {
      const TopicFuzz& t = *topics[i];
      complete &= t.sent >= opt.samples;
      std::printf("    \"%s\": {\"sent\": %" PRIu64 ", \"refused_by_own_writer\": %" PRIu64
                  ", \"writer_error\": \"%s\", "
                  "\"matched_readers\": %u, \"stack_samples_seen\": %" PRIu64 ", \"stack_samples_nonfinite\": %" PRIu64
                  ", \"modes\": {",
                  t.name(), t.sent, t.write_errors, t.last_write_error.c_str(), t.matched_max, t.observed,
                  t.observed_nonfinite);
      for (int m = 0; m < kModeCount; ++m) std::printf("%s\"%s\": %" PRIu64, m ? ", " : "", kModeNames[m], t.modes[m]);
      std::printf("}}%s\n", i + 1 < topics.size() ? "," : "");
    }
    std::printf("  }\n}\n");
    std::fflush(stdout);
    dds_delete(pp);
    if (domain > 0) dds_delete(domain);
    return complete && !stalled ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "toehold-fuzz: %s\n", e.what());
    return 3;
  }
}
