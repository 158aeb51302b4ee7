// toehold-recorder: records the DDS traffic of every topic (or --topics) as
// received CDR into an MCAP file that Foxglove and the MCAP tools open.
// SIGINT or SIGTERM closes the file with its summary; a file cut off by a
// SIGKILL stays readable up to its last complete chunk (chunks close by size
// and on a timer, --chunk-seconds; fsync every --fsync-seconds and on close).
// With --scenario the file starts with the scenario's "toehold.scenario"
// metadata record (its name and YAML text: scenario_record.hpp), so the
// recording says which world it was made in. It never holds the stack back
// and counts what it could not record (recorder.hpp). Exit status 0, or 5
// when a write error (a full disk) ended the recording early: the file then
// holds what came before it; 2, 3, 4 as every service (GuardedMain).
#include <spdlog/spdlog.h>

#include <csignal>

#include "../recorder/recorder.hpp"
#include "../recorder/scenario_record.hpp"
#include "toehold/model/model.hpp"
#include "toehold/services/scenario.hpp"

using namespace toehold;
using namespace toehold::services;

int main(int argc, char** argv) {
  dds::InstallShutdownSignals();
  CLI::App app{"toehold-recorder: record DDS topics into MCAP (omgidl schemas, cdr messages, zstd chunks)"};
  CommonOptions common;
  AddCommonOptions(app, common);
  RecorderOptions opt;
  std::string topics, compression = "zstd", scenario_name, urdf = TOEHOLD_URDF_PATH;
  app.add_option("-o,--output", opt.output, "MCAP file to write")->required();
  app.add_option("--topics", topics, "comma-separated topic names (default: every topic)");
  app.add_option("--compression", compression, "chunk compression")->check(CLI::IsMember({"zstd", "none"}));
  app.add_option("--chunk-size", opt.mcap.chunk_size, "uncompressed bytes per chunk")->check(CLI::Range(1024, 1 << 28));
  app.add_option("--scenario", scenario_name,
                 "the stack's scenario (name or path): recorded in the file as its toehold.scenario metadata");
  app.add_option("--urdf", urdf, "robot description (to read the scenario; its SHA-256 is recorded with it)");
  double chunk_seconds = 1.0;
  app.add_option("--chunk-seconds", chunk_seconds,
                 "seconds after its first message that a chunk closes, on a timer too (bounds what a crash loses)")
      ->check(CLI::Range(0.01, 3600.0));
  app.add_option("--fsync-seconds", opt.fsync_interval_s, "fsync the file this often (0: only when it is closed)")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--history-depth", opt.history_depth,
                 "unread samples each reader keeps per topic (and key) before the oldest is dropped and counted")
      ->check(CLI::Range(1, 1 << 20));
  int64_t write_delay_us = 0;
  app.add_option("--write-delay-us", write_delay_us, "testing only: pause before writing each message (a slow disk)")
      ->check(CLI::Range(int64_t{0}, int64_t{10000000}));
  CLI11_PARSE(app, argc, argv);
  opt.mcap.chunk_duration_ns = static_cast<uint64_t>(chunk_seconds * 1e9);
  opt.write_delay = std::chrono::microseconds(write_delay_us);
  // A file-size limit (RLIMIT_FSIZE) is a write error the recorder handles (EFBIG), as a full disk, not a kill.
  std::signal(SIGXFSZ, SIG_IGN);
  SetUpLogging("recorder", common.log_level);
  return GuardedMain("recorder", [&] {
    opt.topics = ParseTopicList(topics);
    opt.mcap.compression = compression == "none" ? "" : compression;
    opt.mcap.library = "toehold-recorder";
    if (!scenario_name.empty()) {
      const model::Model model = model::Model::FromUrdfFile(urdf);
      const Scenario scenario = LoadScenario(ScenarioPath(scenario_name), model);
      opt.scenario_metadata = ScenarioMetadata(scenario, scenario_name, {}, urdf);
      spdlog::info("scenario '{}' ({}): stored in the file as its {} metadata", scenario.name, scenario.path,
                   kScenarioMetadataName);
    }
    ServiceNode node("recorder", common);
    Recorder recorder(node, opt);
    recorder.Run();
    recorder.Close();
    return recorder.write_error().empty() ? 0 : 5;
  });
}
