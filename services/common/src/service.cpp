#include "toehold/services/service.hpp"

#include <sched.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace toehold::services {

const TopicInfo* FindTopic(std::string_view name) {
  for (const TopicInfo& t : kAllTopics)
    if (t.name == name) return &t;
  return nullptr;
}

void AddCommonOptions(CLI::App& app, CommonOptions& options) {
  app.add_option("--domain", options.domain, "DDS domain id (default: $TOEHOLD_DOMAIN, else 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--log-level", options.log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  app.add_flag("--realtime", options.realtime,
               "Per-tick topics best-effort/keep-last-1 (wall-clock operation) instead of lockstep");
  app.add_option("--heartbeat", options.heartbeat_s, "service_status period in seconds")->check(CLI::Range(0.01, 60.0));
  app.add_option("--rt-priority", options.rt_priority,
                 "SCHED_FIFO priority for the service and its DDS threads, memory locked (0: normal scheduling)")
      ->check(CLI::Range(0, 98));
  app.add_option("--cpu", options.cpu, "pin the service to this CPU (-1: any)")->check(CLI::Range(-1, 1023));
}

int RestartNumber() {
  const char* restart = std::getenv("TOEHOLD_RESTART");
  if (restart == nullptr || *restart == '\0') return 0;
  return std::max(1, std::atoi(restart));
}

std::string ApplyScheduling(const CommonOptions& o) {
  std::string what = "normal scheduling";
  if (o.rt_priority > 0) {
    sched_param param{};
    param.sched_priority = o.rt_priority;
    if (sched_setscheduler(0, SCHED_FIFO, &param) != 0) {
      spdlog::warn(
          "--rt-priority {}: SCHED_FIFO not permitted ({}; needs root, CAP_SYS_NICE or an rtprio limit): "
          "running with normal scheduling",
          o.rt_priority, std::strerror(errno));
    } else {
      what = "SCHED_FIFO priority " + std::to_string(o.rt_priority);
      if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
        spdlog::warn("mlockall: memory not locked ({}): a page fault may cost a deadline", std::strerror(errno));
      } else {
        what += ", memory locked";
      }
    }
  }
  if (o.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(o.cpu, &set);
    if (sched_setaffinity(0, sizeof set, &set) != 0) {
      spdlog::warn("--cpu {}: not pinned ({}): running on any CPU", o.cpu, std::strerror(errno));
    } else {
      what += ", pinned to CPU " + std::to_string(o.cpu);
    }
  }
  return what;
}

void SetUpLogging(const std::string& service, const std::string& level) {
  auto logger = spdlog::stderr_color_mt(service);
  logger->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  logger->set_level(spdlog::level::from_str(level));
  spdlog::set_default_logger(logger);
}

int GuardedMain(const std::string& service, const std::function<int()>& body) {
  try {
    return body();
  } catch (const dds::DdsError& e) {
    spdlog::critical("{}: DDS error: {}", service, e.what());
    return 3;
  } catch (const std::invalid_argument& e) {
    spdlog::critical("{}: bad input: {}", service, e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::critical("{}: {}", service, e.what());
    return 4;
  }
}

ServiceNode::ServiceNode(std::string name, const CommonOptions& options)
    : name_(std::move(name)),
      mode_(options.realtime ? TimeMode::kRealtime : TimeMode::kLockstep),
      heartbeat_(std::chrono::nanoseconds(static_cast<int64_t>(options.heartbeat_s * 1e9))),
      scheduling_(ApplyScheduling(options)),
      participant_(dds::ResolveDomainConfig(options.domain, name_)),
      shutdown_guard_(participant_),
      waitset_(participant_),
      status_topic_(MakeTopic<toehold_msg_ServiceStatus>(participant_, mode_)),
      status_writer_(participant_, status_topic_) {
  waitset_.AttachGuard(shutdown_guard_, kShutdownToken);
  dds::RegisterShutdownGuard(&shutdown_guard_);
  CopyString(status_.service, name_);
  status_.pid = static_cast<int32_t>(getpid());
  status_.state = toehold_msg_SERVICE_STARTING;
  const std::string identity = dds::SecurityIdentity(name_);
  spdlog::info("{} on DDS domain {} ({} mode, {}{})", name_, participant_.domain_id(),
               mode_ == TimeMode::kLockstep ? "lockstep" : "realtime", scheduling_,
               identity.empty() ? std::string() : ", DDS Security as '" + identity + "'");
  PublishStatus();
}

ServiceNode::~ServiceNode() {
  dds::UnregisterShutdownGuard(&shutdown_guard_);
  try {
    SetState(toehold_msg_SERVICE_STOPPING, "shutting down");
    // Let the last status (with the final counters) reach its readers.
    if (!status_writer_.WaitForAcks(std::chrono::milliseconds(200)))
      spdlog::debug("{}: last status not acknowledged", name_);
  } catch (const std::exception& e) {
    spdlog::warn("{}: last status not sent: {}", name_, e.what());
  }
}

void ServiceNode::SetState(toehold_msg_ServiceState state, const std::string& detail) {
  const bool changed = state != status_.state;
  status_.state = state;
  CopyString(status_.detail, detail);
  if (changed) PublishStatus();
}

void ServiceNode::PublishStatus() {
  ++status_.header.seq;
  status_.header.tick = status_.last_tick;
  status_.header.stamp_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  status_writer_.Write(status_);
  last_heartbeat_ = std::chrono::steady_clock::now();
}

void ServiceNode::Run(const std::function<void(dds_attach_t)>& on_ready, const std::function<void()>& after_wait,
                      const std::function<std::chrono::nanoseconds()>& next_wait) {
  while (!dds::ShutdownRequested() && !stop_) {
    const auto since = std::chrono::steady_clock::now() - last_heartbeat_;
    if (since >= heartbeat_) PublishStatus();
    auto wait = since >= heartbeat_ ? heartbeat_ : heartbeat_ - since;
    if (next_wait) wait = std::max(std::chrono::nanoseconds(0), std::min(wait, next_wait()));
    bool shutdown = false;
    for (dds_attach_t token : waitset_.Wait(wait)) {
      if (token == kShutdownToken) {
        shutdown = true;
        break;
      }
      on_ready(token);
      if (stop_) break;
    }
    if (shutdown) break;
    if (after_wait) after_wait();
  }
  spdlog::info("{}: {}", name_, stop_ ? "finished" : "shutdown requested");
}

}  // namespace toehold::services
