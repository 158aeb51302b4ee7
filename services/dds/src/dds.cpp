#include "toehold/dds/dds.hpp"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <mutex>
#include <thread>
#include <vector>

#ifndef TOEHOLD_CYCLONEDDS_CONFIG
#define TOEHOLD_CYCLONEDDS_CONFIG ""
#endif

namespace toehold::dds {

namespace {
std::string Describe(std::string_view call, dds_return_t rc, std::string_view context) {
  std::string s(call);
  if (!context.empty()) {
    s += "(";
    s += context;
    s += ")";
  }
  s += " failed: ";
  s += dds_strretcode(rc);
  return s;
}
}  // namespace

DdsError::DdsError(std::string call, dds_return_t rc, std::string what)
    : std::runtime_error(std::move(what)), call_(std::move(call)), rc_(rc) {}

dds_return_t Check(dds_return_t rc, std::string_view call, std::string_view context) {
  if (rc < 0) throw DdsError(std::string(call), rc, Describe(call, rc, context));
  return rc;
}

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    if (handle_ > 0) dds_delete(handle_);
    handle_ = other.handle_;
    other.handle_ = 0;
  }
  return *this;
}

Entity::~Entity() {
  if (handle_ > 0) dds_delete(handle_);
}

namespace {
// An address or interface name as it may go into the XML (no markup).
bool PlainWord(std::string_view w) {
  return !w.empty() && std::all_of(w.begin(), w.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == ':' || c == '-' || c == '_';
  });
}
}  // namespace

std::string MultiHostFragment(std::string_view peers, std::string_view interface) {
  if (!PlainWord(interface)) {
    throw std::invalid_argument(
        "TOEHOLD_DDS_INTERFACE: expected this host's address or interface name "
        "(TOEHOLD_DDS_PEERS is set), got '" +
        std::string(interface) + "'");
  }
  // An IPv4 address (digits and dots) is an address; anything else an interface name.
  const bool address = std::all_of(interface.begin(), interface.end(),
                                   [](char c) { return std::isdigit(static_cast<unsigned char>(c)) || c == '.'; });
  std::string xml = "<Domain Id=\"any\"><General><Interfaces><NetworkInterface ";
  xml += address ? "address=\"" : "name=\"";
  xml += std::string(interface) + "\"/></Interfaces></General><Discovery><Peers>";
  size_t n = 0;
  for (size_t begin = 0; begin <= peers.size();) {
    const size_t end = std::min(peers.find(',', begin), peers.size());
    const std::string_view peer = peers.substr(begin, end - begin);
    if (!PlainWord(peer)) {
      throw std::invalid_argument("TOEHOLD_DDS_PEERS: expected comma-separated host addresses, got '" +
                                  std::string(peers) + "' (entry " + std::to_string(n + 1) + ": '" + std::string(peer) +
                                  "')");
    }
    xml += "<Peer address=\"" + std::string(peer) + "\"/>";
    ++n;
    begin = end + 1;
  }
  return xml + "</Peers></Discovery></Domain>";
}

std::string SecurityIdentity(std::string_view identity) {
  const char* pki = std::getenv("TOEHOLD_DDS_SECURITY");
  if (!(pki && *pki)) return {};
  if (const char* env = std::getenv("TOEHOLD_DDS_IDENTITY"); env && *env) return env;
  return std::string(identity);
}

DomainConfig ResolveDomainConfig(std::optional<long> cli_domain, std::string_view identity) {
  DomainConfig cfg;
  long domain = 0;
  if (cli_domain) {
    domain = *cli_domain;
  } else if (const char* env = std::getenv("TOEHOLD_DOMAIN"); env && *env) {
    char* end = nullptr;
    domain = std::strtol(env, &end, 10);
    if (*end != '\0') {
      throw std::invalid_argument(std::string("TOEHOLD_DOMAIN: expected a domain id (0..232), got '") + env + "'");
    }
  }
  // 232 is the largest id the default RTPS port mapping can express.
  if (domain < 0 || domain > 232) {
    throw std::invalid_argument("DDS domain id: expected 0..232, got " + std::to_string(domain));
  }
  cfg.domain_id = static_cast<uint32_t>(domain);
  const char* peers = std::getenv("TOEHOLD_DDS_PEERS");
  const bool multihost = peers && *peers;
  if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri && *uri) {
    cfg.source = std::string("CYCLONEDDS_URI=") + uri;
  } else {
    // Loopback, or the multi-host base (its interface and peers added below).
    const std::string path = multihost ? TOEHOLD_CYCLONEDDS_MULTIHOST_CONFIG : TOEHOLD_CYCLONEDDS_CONFIG;
    if (path.empty() || access(path.c_str(), R_OK) != 0) {
      throw std::runtime_error("Cyclone DDS configuration: expected a readable file at '" + path +
                               "' (or set CYCLONEDDS_URI)");
    }
    cfg.cyclone_config = "file://" + path;
    cfg.source = path;
  }
  // A fragment added to the configuration: after $CYCLONEDDS_URI's (Cyclone
  // then no longer reads the variable itself) or the project's file.
  const auto add = [&](const std::string& fragment) {
    if (cfg.cyclone_config.empty()) cfg.cyclone_config = std::getenv("CYCLONEDDS_URI");
    cfg.cyclone_config += "," + fragment;
  };
  if (multihost) {
    const char* iface = std::getenv("TOEHOLD_DDS_INTERFACE");
    add(MultiHostFragment(peers, iface ? iface : ""));
    cfg.source += std::string(", interface ") + iface + ", peers " + peers;
  }
  // DDS Security: this identity's fragment (certificate, key, permissions;
  // deploy/secure/make-pki) added to the configuration.
  if (const char* pki = std::getenv("TOEHOLD_DDS_SECURITY"); pki && *pki) {
    const std::string id = SecurityIdentity(identity);
    if (id.empty()) {
      throw std::invalid_argument(std::string("TOEHOLD_DDS_SECURITY=") + pki +
                                  ": expected an identity (set TOEHOLD_DDS_IDENTITY), got none");
    }
    const std::string fragment = std::string(pki) + "/" + id + ".xml";
    if (access(fragment.c_str(), R_OK) != 0) {
      throw std::runtime_error("DDS Security: expected identity '" + id + "' at '" + fragment +
                               "' (deploy/secure/make-pki " + pki + "), got no readable file");
    }
    add("file://" + fragment);
    cfg.source += ", DDS Security as '" + id + "' (" + fragment + ")";
  }
  return cfg;
}

const char* ToString(QosProfile profile) {
  switch (profile) {
    case QosProfile::kLockstep:
      return "lockstep";
    case QosProfile::kRealtime:
      return "realtime";
    case QosProfile::kCommand:
      return "command";
    case QosProfile::kStatus:
      return "status";
  }
  return "?";
}

Qos::Qos(QosProfile profile) : qos_(dds_create_qos()) {
  switch (profile) {
    case QosProfile::kLockstep:
      dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, 64);
      dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
      break;
    case QosProfile::kRealtime:
      dds_qset_reliability(qos_, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
      break;
    case QosProfile::kCommand:
      dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, 8);
      dds_qset_durability(qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
      break;
    case QosProfile::kStatus:
      dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
      break;
  }
}

Qos::~Qos() {
  if (qos_) dds_delete_qos(qos_);
}

Qos Qos::LosslessReader(QosProfile profile) {
  Qos q(profile);
  if (profile == QosProfile::kRealtime) {
    dds_qset_history(q.qos_, DDS_HISTORY_KEEP_LAST, 4096);
  } else {
    dds_qset_history(q.qos_, DDS_HISTORY_KEEP_ALL, 0);
  }
  return q;
}

Qos Qos::RecorderReader(QosProfile profile, int32_t depth) {
  if (depth < 1)
    throw std::invalid_argument("recorder reader history depth: expected >= 1, got " + std::to_string(depth));
  Qos q(profile);
  dds_qset_history(q.qos_, DDS_HISTORY_KEEP_LAST, depth);
  return q;
}

Qos Qos::DurableWriter(QosProfile profile) {
  Qos q(profile);
  dds_qset_reliability(q.qos_, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q.qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
  return q;
}

Qos Qos::RoleReader(QosProfile profile, std::string_view role) {
  Qos q(profile);
  dds_qset_userdata(q.qos_, role.data(), role.size());
  return q;
}

Qos Qos::HistoryReader(QosProfile profile, int32_t depth) {
  if (depth < 1) throw std::invalid_argument("history reader depth: expected >= 1, got " + std::to_string(depth));
  Qos q(profile);
  dds_qset_reliability(q.qos_, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q.qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q.qos_, DDS_HISTORY_KEEP_LAST, depth);
  return q;
}

Participant::Participant(const DomainConfig& config) : domain_id_(config.domain_id) {
  const std::string what = "domain " + std::to_string(config.domain_id) + ", config " + config.source;
  if (!config.cyclone_config.empty()) {
    const dds_entity_t d = dds_create_domain(config.domain_id, config.cyclone_config.c_str());
    // PRECONDITION_NOT_MET: this process made the domain already; reuse it.
    if (d != DDS_RETCODE_PRECONDITION_NOT_MET) domain_ = Entity(Check(d, "dds_create_domain", what));
  }
  participant_ =
      Entity(Check(dds_create_participant(config.domain_id, nullptr, nullptr), "dds_create_participant", what));
}

Topic::Topic(const Participant& participant, const dds_topic_descriptor_t* descriptor, std::string name,
             QosProfile profile)
    : name_(std::move(name)), profile_(profile), descriptor_(descriptor) {
  Qos qos(profile);
  topic_ = Entity(Check(dds_create_topic(participant.handle(), descriptor, name_.c_str(), qos.get(), nullptr),
                        "dds_create_topic", name_));
}

RawReader::RawReader(const Participant& participant, const Topic& topic) : topic_name_(topic.name()) {
  Qos qos(topic.profile());
  reader_ = Entity(Check(dds_create_reader(participant.handle(), topic.handle(), qos.get(), nullptr),
                         "dds_create_reader", topic_name_));
}

RawReader::RawReader(const Participant& participant, const Topic& topic, const Qos& qos) : topic_name_(topic.name()) {
  reader_ = Entity(Check(dds_create_reader(participant.handle(), topic.handle(), qos.get(), nullptr),
                         "dds_create_reader", topic_name_));
}

uint64_t RawReader::SamplesLost() const {
  dds_sample_lost_status_t st;
  Check(dds_get_sample_lost_status(reader_.handle(), &st), "dds_get_sample_lost_status", topic_name_);
  return st.total_count;
}

uint32_t RawReader::MatchedPublications() const {
  // A reader's matched writers: the subscription-matched status (the
  // publication-matched one is a writer's and fails on a reader).
  dds_subscription_matched_status_t st;
  Check(dds_get_subscription_matched_status(reader_.handle(), &st), "dds_get_subscription_matched_status", topic_name_);
  return st.current_count;
}

bool RawReader::IsMatched(dds_instance_handle_t publication) const {
  dds_instance_handle_t handles[64];
  const dds_return_t n = Check(dds_get_matched_publications(reader_.handle(), handles, std::size(handles)),
                               "dds_get_matched_publications", topic_name_);
  if (static_cast<size_t>(n) > std::size(handles)) return true;  // more writers than we list: take it as there
  return std::find(handles, handles + n, publication) != handles + n;
}

RawWriter::RawWriter(const Participant& participant, const Topic& topic)
    : RawWriter(participant, topic, Qos(topic.profile())) {}

RawWriter::RawWriter(const Participant& participant, const Topic& topic, const Qos& qos) : topic_name_(topic.name()) {
  writer_ = Entity(Check(dds_create_writer(participant.handle(), topic.handle(), qos.get(), nullptr),
                         "dds_create_writer", topic_name_));
}

void RawWriter::WriteSample(const void* sample) {
  Check(dds_write(writer_.handle(), sample), "dds_write", topic_name_);
}

void RawWriter::WriteSample(const void* sample, dds_time_t source_timestamp) {
  Check(dds_write_ts(writer_.handle(), sample, source_timestamp), "dds_write_ts", topic_name_);
}

uint32_t RawWriter::MatchedSubscriptions() const {
  dds_publication_matched_status_t st;
  Check(dds_get_publication_matched_status(writer_.handle(), &st), "dds_get_publication_matched_status", topic_name_);
  return st.current_count;
}

bool RawWriter::WaitForAcks(std::chrono::milliseconds timeout) const {
  const dds_return_t rc = dds_wait_for_acks(writer_.handle(), DDS_MSECS(timeout.count()));
  if (rc == DDS_RETCODE_TIMEOUT) return false;
  Check(rc, "dds_wait_for_acks", topic_name_);
  return true;
}

uint32_t RawWriter::MatchedSubscriptionsWithRole(std::string_view role) const {
  std::vector<dds_instance_handle_t> readers(std::max<uint32_t>(MatchedSubscriptions(), 1) + 8);
  const dds_return_t n = Check(dds_get_matched_subscriptions(writer_.handle(), readers.data(), readers.size()),
                               "dds_get_matched_subscriptions", topic_name_);
  uint32_t count = 0;
  for (size_t i = 0; i < std::min<size_t>(static_cast<size_t>(n), readers.size()); ++i) {
    dds_builtintopic_endpoint_t* r = dds_get_matched_subscription_data(writer_.handle(), readers[i]);
    if (!r) continue;  // unmatched meanwhile
    void* value = nullptr;
    size_t size = 0;
    if (r->qos && dds_qget_userdata(r->qos, &value, &size) &&
        std::string_view(static_cast<const char*>(value), size) == role)
      ++count;
    dds_free(value);
    dds_builtintopic_free_endpoint(r);
  }
  return count;
}

bool RawWriter::WaitForSubscribers(uint32_t count, std::chrono::milliseconds timeout) const {
  return WaitMatched([&] { return MatchedSubscriptions() >= count; }, timeout);
}

bool RawWriter::WaitForSubscriberRole(std::string_view role, std::chrono::milliseconds timeout) const {
  return WaitMatched([&] { return MatchedSubscriptionsWithRole(role) > 0; }, timeout);
}

template <class Done>
bool RawWriter::WaitMatched(Done done, std::chrono::milliseconds timeout) const {
  // A waitset on the writer's publication-matched status: blocks, no polling.
  Check(dds_set_status_mask(writer_.handle(), DDS_PUBLICATION_MATCHED_STATUS), "dds_set_status_mask", topic_name_);
  const dds_entity_t participant = dds_get_participant(writer_.handle());
  Entity ws(Check(dds_create_waitset(participant), "dds_create_waitset", topic_name_));
  Check(dds_waitset_attach(ws.handle(), writer_.handle(), 0), "dds_waitset_attach", topic_name_);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (done()) return true;
    const auto left = deadline - std::chrono::steady_clock::now();
    if (left <= std::chrono::nanoseconds::zero()) return false;
    dds_attach_t x;
    Check(dds_waitset_wait(ws.handle(), &x, 1, std::chrono::duration_cast<std::chrono::nanoseconds>(left).count()),
          "dds_waitset_wait", topic_name_);
    uint32_t status = 0;
    dds_take_status(writer_.handle(), &status, DDS_PUBLICATION_MATCHED_STATUS);
  }
}

GuardCondition::GuardCondition(const Participant& participant)
    : guard_(Check(dds_create_guardcondition(participant.handle()), "dds_create_guardcondition")) {}

void GuardCondition::Trigger() { Check(dds_set_guardcondition(guard_.handle(), true), "dds_set_guardcondition"); }
void GuardCondition::Reset() { Check(dds_set_guardcondition(guard_.handle(), false), "dds_set_guardcondition"); }

WaitSet::WaitSet(const Participant& participant)
    : waitset_(Check(dds_create_waitset(participant.handle()), "dds_create_waitset")) {}

void WaitSet::AttachReader(const RawReader& reader, dds_attach_t token) {
  Entity rc(
      Check(dds_create_readcondition(reader.handle(), DDS_ANY_STATE), "dds_create_readcondition", reader.topic_name()));
  Check(dds_waitset_attach(waitset_.handle(), rc.handle(), token), "dds_waitset_attach", reader.topic_name());
  read_conditions_.push_back(std::move(rc));
  ++attached_;
  triggered_.reserve(attached_);
}

void WaitSet::AttachGuard(const GuardCondition& guard, dds_attach_t token) {
  Check(dds_waitset_attach(waitset_.handle(), guard.handle(), token), "dds_waitset_attach", "guard condition");
  ++attached_;
  triggered_.reserve(attached_);
}

const std::vector<dds_attach_t>& WaitSet::Wait(std::chrono::nanoseconds timeout) {
  triggered_.resize(attached_);
  const dds_return_t n = Check(
      dds_waitset_wait(waitset_.handle(), triggered_.data(), triggered_.size(), timeout.count()), "dds_waitset_wait");
  triggered_.resize(std::min<size_t>(static_cast<size_t>(n), attached_));
  return triggered_;
}

namespace {
std::atomic<bool> g_shutdown{false};
std::mutex g_guards_mutex;
std::vector<GuardCondition*> g_guards;

void TriggerGuards() {
  g_shutdown.store(true);
  std::lock_guard<std::mutex> lock(g_guards_mutex);
  for (GuardCondition* g : g_guards) dds_set_guardcondition(g->handle(), true);
}
}  // namespace

void InstallShutdownSignals() {
  static std::once_flag once;
  std::call_once(once, [] {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    std::thread([set]() {
      for (;;) {
        int sig = 0;
        if (sigwait(&set, &sig) != 0) continue;
        if (g_shutdown.load()) _exit(130);  // second signal: give up on a clean exit
        TriggerGuards();
      }
    }).detach();
  });
}

bool ShutdownRequested() { return g_shutdown.load(); }

void RegisterShutdownGuard(GuardCondition* guard) {
  std::lock_guard<std::mutex> lock(g_guards_mutex);
  g_guards.push_back(guard);
  if (g_shutdown.load()) guard->Trigger();
}

void UnregisterShutdownGuard(GuardCondition* guard) {
  std::lock_guard<std::mutex> lock(g_guards_mutex);
  g_guards.erase(std::remove(g_guards.begin(), g_guards.end(), guard), g_guards.end());
}

void RequestShutdown() { TriggerGuards(); }

}  // namespace toehold::dds
