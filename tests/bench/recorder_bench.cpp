// recorder-bench: how fast toehold-recorder takes the full set of per-tick
// topics. A publisher in this process writes one sample on each of the six
// per-tick topics per "tick" (robot_state, ground_truth, estimator_state,
// planner_reference, joint_command, controller_diagnostics) at --rate for
// --ticks ticks; then the recording is read back and counted. Prints JSON:
//   build/bin/recorder-bench [--ticks 20000] [--rate 7500]
// --rate paces the publisher (ticks/s; 0 = flat out). The per-tick writers
// use the lockstep profile (reliable, keep-last 64) and the recorder's
// readers keep 1000 unread samples (--history-depth): a recorder that falls
// further behind loses the oldest, never slows the publisher, and counts
// them ("recorder_dropped", from its toehold.recorder record);
// "dropped_samples" counts what did not reach the file. Run it at 5x the
// full stack's lockstep rate.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "../fixtures/sample_fill.hpp"
#include "child_process.hpp"
#include "toehold/mcap/mcap.hpp"
#include "toehold/services/topics.hpp"

using namespace toehold;

int main(int argc, char** argv) {
  CLI::App app{"recorder-bench: recorder throughput for the full per-tick topic set"};
  int ticks = 20000;
  double rate = 7500;
  std::string bin_dir = TOEHOLD_BIN_DIR_DEFAULT;
  app.add_option("--ticks", ticks);
  app.add_option("--rate", rate, "ticks per second (0: as fast as possible)");
  app.add_option("--bin-dir", bin_dir);
  CLI11_PARSE(app, argc, argv);
  setenv("TOEHOLD_BIN_DIR", bin_dir.c_str(), 0);
  if (!std::getenv("TOEHOLD_DOMAIN")) setenv("TOEHOLD_DOMAIN", "201", 1);
  const std::string file = "/tmp/toehold-recorder-bench-" + std::to_string(getpid()) + ".mcap";
  const char* per_tick[] = {"toehold/robot_state",       "toehold/ground_truth",  "toehold/estimator_state",
                            "toehold/planner_reference", "toehold/joint_command", "toehold/controller_diagnostics"};
  testkit::ChildProcess rec({testkit::BinaryPath("toehold-recorder"), "-o", file, "--topics",
                             std::string(per_tick[0]) + "," + per_tick[1] + "," + per_tick[2] + "," + per_tick[3] +
                                 "," + per_tick[4] + "," + per_tick[5]},
                            {}, file + ".log");
  dds::Participant participant(dds::ResolveDomainConfig(std::nullopt));
  toehold_msg_RobotState rs;
  toehold_msg_GroundTruth gt;
  toehold_msg_EstimatorState es;
  toehold_msg_PlannerReference pr;
  toehold_msg_JointCommand jc;
  toehold_msg_ControllerDiagnostics cd;
  testkit::FillSample(rs, 1);
  testkit::FillSample(gt, 2);
  testkit::FillSample(es, 3);
  testkit::FillSample(pr, 4);
  testkit::FillSample(jc, 5);
  testkit::FillSample(cd, 6);
  const void* samples[] = {&rs, &gt, &es, &pr, &jc, &cd};
  std::vector<dds::Topic> topics;
  topics.reserve(6);
  std::vector<std::unique_ptr<dds::RawWriter>> writers;
  for (const char* name : per_tick) {
    topics.push_back(services::MakeTopic(participant, *services::FindTopic(name), services::TimeMode::kLockstep));
    writers.push_back(std::make_unique<dds::RawWriter>(participant, topics.back()));
  }
  for (auto& w : writers) {
    if (!w->WaitForSubscribers(1, std::chrono::seconds(20))) {
      std::fprintf(stderr, "recorder did not subscribe to %s\n", w->topic_name().c_str());
      return 1;
    }
  }
  size_t bytes_per_tick = 0;
  for (int k = 0; k < 6; ++k) bytes_per_tick += topics[static_cast<size_t>(k)].descriptor()->m_size;
  const auto t0 = std::chrono::steady_clock::now();
  for (int t = 0; t < ticks; ++t) {
    if (rate > 0) std::this_thread::sleep_until(t0 + std::chrono::nanoseconds(static_cast<int64_t>(t * 1e9 / rate)));
    rs.header.tick = gt.header.tick = es.header.tick = pr.header.tick = jc.header.tick = cd.header.tick =
        static_cast<uint64_t>(t);
    // Numbered as every Toehold writer numbers its samples: the recorder counts the gaps.
    rs.header.seq = gt.header.seq = es.header.seq = pr.header.seq = jc.header.seq = cd.header.seq =
        static_cast<uint64_t>(t) + 1;
    for (int k = 0; k < 6; ++k) writers[static_cast<size_t>(k)]->WriteSample(samples[k]);
  }
  for (auto& w : writers) dds_wait_for_acks(w->handle(), DDS_SECS(60));
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rec.Signal(SIGINT);
  const auto st = rec.Wait(std::chrono::seconds(30));
  const mcap::Reader r(file);
  struct stat s {};
  stat(file.c_str(), &s);
  const uint64_t published = static_cast<uint64_t>(ticks) * 6;
  const uint64_t recorded = r.statistics().message_count;
  nlohmann::json j;
  j["ticks"] = ticks;
  j["target_ticks_per_s"] = rate;
  j["published_samples"] = published;
  j["recorded_samples"] = recorded;
  j["dropped_samples"] = published - recorded;
  const mcap::Metadata* stats = r.FindMetadata("toehold.recorder");
  j["recorder_dropped"] = stats ? std::stoull(stats->values.at("dropped")) : 0;
  j["elapsed_s"] = elapsed;
  j["samples_per_s"] = static_cast<double>(recorded) / elapsed;
  j["payload_mb_per_s"] = static_cast<double>(bytes_per_tick) * ticks / elapsed / 1e6;
  j["ticks_per_s"] = ticks / elapsed;
  j["multiple_of_1khz_stack"] = ticks / elapsed / 1000.0;
  j["file_mb"] = static_cast<double>(s.st_size) / 1e6;
  j["recorder_exit_ok"] = st && WIFEXITED(*st) && WEXITSTATUS(*st) == 0;
  std::printf("%s\n", j.dump(2).c_str());
  std::remove(file.c_str());
  std::remove((file + ".log").c_str());
  return recorded == published ? 0 : 1;
}
