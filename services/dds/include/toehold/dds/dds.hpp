// Small RAII layer over the Cyclone DDS C API.
//
// Every dds_* call that can fail goes through Check(), which throws DdsError
// naming the call, the topic or entity it was about, and dds_strretcode().
// Entities are move-only owners that dds_delete() on destruction.
#pragma once

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace toehold::dds {

class DdsError : public std::runtime_error {
 public:
  DdsError(std::string call, dds_return_t rc, std::string what);
  dds_return_t code() const { return rc_; }
  const std::string& call() const { return call_; }

 private:
  std::string call_;
  dds_return_t rc_;
};

// Throws DdsError when rc < 0. `context` names what the call was about.
dds_return_t Check(dds_return_t rc, std::string_view call, std::string_view context = {});

// Owns one DDS entity handle.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(other.handle_) { other.handle_ = 0; }
  Entity& operator=(Entity&& other) noexcept;
  ~Entity();
  dds_entity_t handle() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }

 private:
  dds_entity_t handle_ = 0;
};

// Where the domain id and the Cyclone configuration come from.
struct DomainConfig {
  uint32_t domain_id = 0;
  // XML text or file:// URI passed to dds_create_domain; empty when
  // CYCLONEDDS_URI is set (Cyclone then reads it itself).
  std::string cyclone_config;
  std::string source;  // human-readable: where the config came from
};

// Domain id: `cli_domain` if given, else $TOEHOLD_DOMAIN, else 0 (refuses a
// non-numeric or out-of-range value with a message naming it). Config:
// $CYCLONEDDS_URI if set, else the project's loopback.xml, or with
// $TOEHOLD_DDS_PEERS (several hosts) its multihost.xml and the interface
// $TOEHOLD_DDS_INTERFACE and the peers (MultiHostFragment); with
// $TOEHOLD_DDS_SECURITY=<dir> (deploy/secure/make-pki) the DDS Security
// fragment <dir>/<identity>.xml is added, the identity $TOEHOLD_DDS_IDENTITY
// if set, else `identity` (a service's name); refused with a message naming
// what is missing when there is none or its file is not there.
DomainConfig ResolveDomainConfig(std::optional<long> cli_domain, std::string_view identity = {});
// The Cyclone configuration fragment of a multi-host stack: this host's
// interface (an IPv4 address, or an interface name) and the unicast peers,
// every host's address (this one's too: its own services find each other
// through it), comma-separated. Refuses an empty or non-plain word
// (std::invalid_argument naming the variable and the entry).
std::string MultiHostFragment(std::string_view peers, std::string_view interface);
// The DDS Security identity a participant of `identity` takes ("" without $TOEHOLD_DDS_SECURITY).
std::string SecurityIdentity(std::string_view identity);

// Explicit QoS profiles of the project (DESIGN.md, "Wire contract").
enum class QosProfile {
  kLockstep,  // reliable, keep-last 64: nothing lost while the chain waits
  kRealtime,  // best-effort, keep-last 1: newest sample wins
  kCommand,   // reliable, transient-local, keep-last 8: commands and plans
  kStatus,    // reliable, transient-local, keep-last 1 per key
};
const char* ToString(QosProfile profile);

// A dds_qos_t owner filled from a profile.
class Qos {
 public:
  explicit Qos(QosProfile profile);
  // A test's reader that must not lose samples: reliable profiles get
  // KEEP_ALL history (unbounded: it grows while the reader does not take);
  // best-effort ones a deep KEEP_LAST.
  static Qos LosslessReader(QosProfile profile);
  // A recorder's reader: the profile's reliability and durability with a
  // bounded KEEP_LAST `depth` (per instance): a recorder that falls behind
  // loses its oldest unread samples instead of growing. (In Cyclone 0.10 no
  // reader holds back our writers: every profile is KEEP_LAST, and a
  // KEEP_LAST writer drops its oldest unacknowledged sample beyond its depth
  // and never blocks, ddsi_endpoint.c/dds_whc.c. The receive thread stores
  // and acknowledges into a reader's history whatever the application does,
  // so KEEP_ALL grows without bound while the recorder is slow, and KEEP_ALL
  // with resource limits makes that thread retry a rejected reliable sample
  // until it fits, stalling every delivery to the recorder's process.)
  static Qos RecorderReader(QosProfile profile, int32_t depth);
  // A writer whose last samples outlive a reader's restart: the profile,
  // reliable and transient-local (a late reader asking for it gets the
  // writer's history; the profile's volatile readers get nothing old).
  static Qos DurableWriter(QosProfile profile);
  // The reader of that history: reliable, transient-local, keep-last `depth`.
  static Qos HistoryReader(QosProfile profile, int32_t depth);
  // The profile's reader that says which service reads: `role` in its QoS
  // user_data (what DDS discovery carries of a reader), so a writer can wait
  // for that reader in particular (RawWriter::WaitForSubscriberRole). It is
  // a name, not authentication: anyone can claim it (DDS Security decides
  // who may read and write).
  static Qos RoleReader(QosProfile profile, std::string_view role);
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  Qos(Qos&& o) noexcept : qos_(o.qos_) { o.qos_ = nullptr; }
  ~Qos();
  const dds_qos_t* get() const { return qos_; }
  dds_qos_t* get() { return qos_; }

 private:
  dds_qos_t* qos_;
};

class Participant {
 public:
  explicit Participant(const DomainConfig& config);
  dds_entity_t handle() const { return participant_.handle(); }
  uint32_t domain_id() const { return domain_id_; }

 private:
  Entity domain_;  // only when we created the domain from our own config
  Entity participant_;
  uint32_t domain_id_;
};

class Topic {
 public:
  Topic(const Participant& participant, const dds_topic_descriptor_t* descriptor, std::string name, QosProfile profile);
  dds_entity_t handle() const { return topic_.handle(); }
  const std::string& name() const { return name_; }
  QosProfile profile() const { return profile_; }
  const dds_topic_descriptor_t* descriptor() const { return descriptor_; }

 private:
  Entity topic_;
  std::string name_;
  QosProfile profile_;
  const dds_topic_descriptor_t* descriptor_;
};

// Untyped reader/writer; typed access through the templates below.
class RawReader {
 public:
  RawReader(const Participant& participant, const Topic& topic);
  RawReader(const Participant& participant, const Topic& topic, const Qos& qos);
  dds_entity_t handle() const { return reader_.handle(); }
  const std::string& topic_name() const { return topic_name_; }
  // Number of writers matched right now.
  uint32_t MatchedPublications() const;
  // Whether the writer with this publication handle (dds_sample_info_t's) is matched right now.
  bool IsMatched(dds_instance_handle_t publication) const;
  // Samples the middleware reports lost on this reader so far.
  uint64_t SamplesLost() const;

 private:
  Entity reader_;
  std::string topic_name_;
};

class RawWriter {
 public:
  RawWriter(const Participant& participant, const Topic& topic);
  RawWriter(const Participant& participant, const Topic& topic, const Qos& qos);
  dds_entity_t handle() const { return writer_.handle(); }
  const std::string& topic_name() const { return topic_name_; }
  void WriteSample(const void* sample);
  void WriteSample(const void* sample, dds_time_t source_timestamp);
  uint32_t MatchedSubscriptions() const;
  // Blocks until `count` readers are matched or the timeout passes (returns false).
  bool WaitForSubscribers(uint32_t count, std::chrono::milliseconds timeout) const;
  // Matched readers whose user_data is `role` (Qos::RoleReader) right now.
  uint32_t MatchedSubscriptionsWithRole(std::string_view role) const;
  // Blocks until a reader with that role is matched or the timeout passes (returns false).
  bool WaitForSubscriberRole(std::string_view role, std::chrono::milliseconds timeout) const;
  // Blocks until every matched reliable reader acknowledged what was written,
  // or the timeout passes (returns false); other failures throw DdsError.
  bool WaitForAcks(std::chrono::milliseconds timeout) const;

 private:
  // Waits on the writer's publication-matched status until `done()`.
  template <class Done>
  bool WaitMatched(Done done, std::chrono::milliseconds timeout) const;

  Entity writer_;
  std::string topic_name_;
};

template <class T>
class Writer : public RawWriter {
 public:
  using RawWriter::RawWriter;
  void Write(const T& sample) { WriteSample(&sample); }
};

// Reader of a fixed-size type: takes samples into caller-owned storage, no
// heap allocation per sample (the generated types hold no pointers).
template <class T>
class Reader : public RawReader {
 public:
  using RawReader::RawReader;
  // Takes the oldest valid sample; false when none is left.
  bool Take(T& out, dds_sample_info_t* info_out = nullptr) {
    for (;;) {
      void* samples[1] = {&out};
      dds_sample_info_t info;
      const dds_return_t n = Check(dds_take(handle(), samples, &info, 1, 1), "dds_take", topic_name());
      if (n == 0) return false;
      if (!info.valid_data) continue;  // instance state change only
      if (info_out) *info_out = info;
      return true;
    }
  }
};

// A condition the signal thread (or anyone) can trigger to wake a waitset.
class GuardCondition {
 public:
  explicit GuardCondition(const Participant& participant);
  dds_entity_t handle() const { return guard_.handle(); }
  void Trigger();
  void Reset();

 private:
  Entity guard_;
};

class WaitSet {
 public:
  explicit WaitSet(const Participant& participant);
  // Wakes when the reader has data available.
  void AttachReader(const RawReader& reader, dds_attach_t token);
  void AttachGuard(const GuardCondition& guard, dds_attach_t token);
  // Blocks until something attached triggers or `timeout` passes; returns the
  // tokens that triggered (empty on timeout). No sleeping, no polling.
  const std::vector<dds_attach_t>& Wait(std::chrono::nanoseconds timeout);

 private:
  Entity waitset_;
  std::vector<Entity> read_conditions_;
  std::vector<dds_attach_t> triggered_;
  size_t attached_ = 0;
};

// SIGINT/SIGTERM handling without async-signal-unsafe work: the signals are
// blocked in every thread and one thread sigwait()s for them, then triggers
// the registered guard conditions. Call InstallShutdownSignals() first thing
// in main, before any DDS thread starts, so every thread inherits the mask.
// A second signal while shutting down exits at once with status 130.
void InstallShutdownSignals();
bool ShutdownRequested();
void RegisterShutdownGuard(GuardCondition* guard);
void UnregisterShutdownGuard(GuardCondition* guard);
// For tests and in-process use: behaves like a received SIGINT.
void RequestShutdown();

}  // namespace toehold::dds
