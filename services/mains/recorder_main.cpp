// toehold-recorder: records the DDS traffic of every topic (or --topics) as
// received CDR into an MCAP file that Foxglove and the MCAP tools open.
// SIGINT or SIGTERM closes the file with its summary; a file cut off by a
// SIGKILL stays readable up to its last complete chunk.
#include "../recorder/recorder.hpp"

#include <spdlog/spdlog.h>

using namespace toehold;
using namespace toehold::services;

int main(int argc, char** argv) {
  dds::InstallShutdownSignals();
  CLI::App app{"toehold-recorder: record DDS topics into MCAP (omgidl schemas, cdr messages, zstd chunks)"};
  CommonOptions common;
  AddCommonOptions(app, common);
  RecorderOptions opt;
  std::string topics, compression = "zstd";
  app.add_option("-o,--output", opt.output, "MCAP file to write")->required();
  app.add_option("--topics", topics, "comma-separated topic names (default: every topic)");
  app.add_option("--compression", compression, "chunk compression")->check(CLI::IsMember({"zstd", "none"}));
  app.add_option("--chunk-size", opt.mcap.chunk_size, "uncompressed bytes per chunk")->check(CLI::Range(1024, 1 << 28));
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
    ServiceNode node("recorder", common);
    Recorder recorder(node, opt);
    recorder.Run();
    recorder.Close();
    return 0;
  });
}
