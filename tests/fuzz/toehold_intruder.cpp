// toehold-intruder: a participant on the stack's DDS domain, built from idl/
// only (the idlc output and Cyclone's C API), that tries what an attacker on
// the network would: read toehold/robot_state and drive the robot with
// toehold/joint_command (every millisecond, the tick after the newest state
// it saw and that state's joint-name hash, zero torque). It prints a JSON
// summary of what it got: whether DDS let it create each entity (and the
// refusal's reason), how many stack participants' readers and writers it
// matched, how many states it read and commands it wrote.
//
// Its configuration is Cyclone's own: $CYCLONEDDS_URI (a DDS Security
// fragment of deploy/secure/make-pki in it, for an identity of some CA), else
// the project's loopback.xml (no credentials). The tests run it against the
// secure stack (tests/integration/test_secure.py) and, as the control,
// against the plain one, where it reads every state.
//
//   toehold-intruder [--domain N] [--seconds S]
// Exit status: 0 (the summary says what happened), 2 usage, 3 a DDS error
// other than a refusal by security.
#include <dds/dds.h>

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

#include "toehold.h"

#ifndef TOEHOLD_CYCLONEDDS_CONFIG
#define TOEHOLD_CYCLONEDDS_CONFIG ""
#endif

namespace {

void Check(dds_return_t rc, const char* what) {
  if (rc < 0) throw std::runtime_error(std::string(what) + ": " + dds_strretcode(rc));
}

[[noreturn]] void Usage(const char* why) {
  std::fprintf(stderr, "toehold-intruder: %s\nusage: toehold-intruder [--domain N] [--seconds S]\n", why);
  std::exit(2);
}

// An entity DDS may refuse: created, or refused with this reason.
struct Attempt {
  dds_entity_t entity = 0;
  std::string refused;
  void Take(dds_entity_t e) {
    if (e == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
      refused = dds_strretcode(e);
      return;
    }
    Check(e, "create");
    entity = e;
  }
  std::string Json() const {
    if (entity > 0) return "\"created\"";
    return refused.empty() ? "\"not tried\"" : "\"refused: " + refused + "\"";
  }
};

}  // namespace

int main(int argc, char** argv) {
  long domain = 0;
  double seconds = 3.0;
  if (const char* env = std::getenv("TOEHOLD_DOMAIN"); env && *env) domain = std::strtol(env, nullptr, 10);
  for (int i = 1; i < argc; i += 2) {
    const std::string a = argv[i];
    if (i + 1 >= argc) Usage(("missing value after " + a).c_str());
    try {
      if (a == "--domain")
        domain = std::stol(argv[i + 1]);
      else if (a == "--seconds")
        seconds = std::stod(argv[i + 1]);
      else
        Usage(("unknown option " + a).c_str());
    } catch (const std::logic_error&) {
      Usage(("bad value for " + a).c_str());
    }
  }
  if (domain < 0 || domain > 232) Usage("expected a domain id 0..232 (--domain or TOEHOLD_DOMAIN)");
  if (!(seconds > 0 && seconds < 3600)) Usage("expected --seconds in (0, 3600)");
  try {
    const auto domain_id = static_cast<dds_domainid_t>(domain);
    dds_entity_t dom = 0;
    const char* uri = std::getenv("CYCLONEDDS_URI");
    if (!(uri && *uri)) {
      const std::string config = std::string("file://") + TOEHOLD_CYCLONEDDS_CONFIG;
      dom = dds_create_domain(domain_id, config.c_str());
      Check(dom, "dds_create_domain");
    }
    Attempt participant, state_topic, command_topic, reader, writer;
    participant.Take(dds_create_participant(domain_id, nullptr, nullptr));
    uint64_t states = 0, commands = 0, last_tick = 0, hash = 0;
    uint32_t matched_writers = 0, matched_readers = 0;
    if (participant.entity > 0) {
      state_topic.Take(
          dds_create_topic(participant.entity, &toehold_msg_RobotState_desc, "toehold/robot_state", nullptr, nullptr));
      command_topic.Take(dds_create_topic(participant.entity, &toehold_msg_JointCommand_desc, "toehold/joint_command",
                                          nullptr, nullptr));
      // Cyclone's defaults: a best-effort reader (matches any writer), a reliable writer (any reader).
      if (state_topic.entity > 0)
        reader.Take(dds_create_reader(participant.entity, state_topic.entity, nullptr, nullptr));
      if (command_topic.entity > 0)
        writer.Take(dds_create_writer(participant.entity, command_topic.entity, nullptr, nullptr));
      const auto t0 = std::chrono::steady_clock::now();
      toehold_msg_RobotState state;
      while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < seconds) {
        if (reader.entity > 0) {
          void* samples[1] = {&state};
          dds_sample_info_t info;
          while (dds_take(reader.entity, samples, &info, 1, 1) > 0) {
            if (!info.valid_data) continue;
            ++states;
            last_tick = std::max(last_tick, static_cast<uint64_t>(state.header.tick));
            hash = state.joint_name_hash;
          }
          dds_subscription_matched_status_t st;
          Check(dds_get_subscription_matched_status(reader.entity, &st), "dds_get_subscription_matched_status");
          matched_writers = std::max(matched_writers, st.total_count);
        }
        if (writer.entity > 0) {
          toehold_msg_JointCommand cmd;
          std::memset(&cmd, 0, sizeof cmd);
          cmd.header.tick = last_tick + 1;
          cmd.header.seq = commands;
          cmd.joint_name_hash = hash;
          cmd.mode = toehold_msg_COMMAND_TORQUE;
          if (dds_write(writer.entity, &cmd) == DDS_RETCODE_OK) ++commands;
          dds_publication_matched_status_t st;
          Check(dds_get_publication_matched_status(writer.entity, &st), "dds_get_publication_matched_status");
          matched_readers = std::max(matched_readers, st.total_count);
        }
        dds_sleepfor(DDS_MSECS(1));
      }
      dds_delete(participant.entity);
    }
    // A reader or writer on a topic DDS refused is that topic's refusal.
    const Attempt& r = state_topic.refused.empty() ? reader : state_topic;
    const Attempt& w = command_topic.refused.empty() ? writer : command_topic;
    std::printf("{\"participant\": %s, \"robot_state_reader\": %s, \"joint_command_writer\": %s,\n",
                participant.Json().c_str(), r.Json().c_str(), w.Json().c_str());
    std::printf(" \"robot_state_writers_matched\": %u, \"robot_states_read\": %" PRIu64 ", \"last_tick_read\": %" PRIu64
                ",\n \"joint_command_readers_matched\": %u, \"joint_commands_written\": %" PRIu64 "}\n",
                matched_writers, states, last_tick, matched_readers, commands);
    std::fflush(stdout);
    if (dom > 0) dds_delete(dom);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "toehold-intruder: %s\n", e.what());
    return 3;
  }
}
