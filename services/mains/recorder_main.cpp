// toehold-recorder: records the DDS traffic of every topic (or --topics) as
// received CDR into an MCAP file that Foxglove and the MCAP tools open.
// SIGINT or SIGTERM closes the file with its summary; a file cut off by a
// SIGKILL stays readable up to its last complete chunk. With --scenario the
// file starts with the scenario's "toehold.scenario" metadata record (its
// name and YAML text: scenario_record.hpp), so the recording says which
// world it was made in.
#include "../recorder/recorder.hpp"
#include "../recorder/scenario_record.hpp"
#include "toehold/model/model.hpp"
#include "toehold/services/scenario.hpp"

#include <spdlog/spdlog.h>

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
  app.add_option("--chunk-seconds", chunk_seconds, "log time that closes a chunk too (bounds what a crash loses)")
      ->check(CLI::Range(0.01, 3600.0));
  CLI11_PARSE(app, argc, argv);
  opt.mcap.chunk_duration_ns = static_cast<uint64_t>(chunk_seconds * 1e9);
  SetUpLogging("recorder", common.log_level);
  return GuardedMain("recorder", [&] {
    opt.topics = ParseTopicList(topics);
    opt.mcap.compression = compression == "none" ? "" : compression;
    opt.mcap.library = "toehold-recorder";
    if (!scenario_name.empty()) {
      const model::Model model = model::Model::FromUrdfFile(urdf);
      const Scenario scenario = LoadScenario(ScenarioPath(scenario_name), model);
      opt.scenario_metadata = ScenarioMetadata(scenario, scenario_name, {}, urdf);
      spdlog::info("scenario '{}' ({}): stored in the file as its {} metadata", scenario.name, scenario.path, kScenarioMetadataName);
    }
    ServiceNode node("recorder", common);
    Recorder recorder(node, opt);
    recorder.Run();
    recorder.Close();
    return 0;
  });
}
