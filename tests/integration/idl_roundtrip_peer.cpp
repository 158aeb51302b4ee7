// Publisher side of the IDL round-trip test: writes `--count` samples of
// every wire type, each filled from its seed, and waits until the readers
// acknowledged them.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <vector>

#include "../fixtures/sample_fill.hpp"
#include "wire_types.hpp"

using namespace toehold;

int main(int argc, char** argv) {
  CLI::App app{"IDL round-trip publisher (test helper)"};
  int count = 5;
  app.add_option("--count", count);
  CLI11_PARSE(app, argc, argv);
  try {
    dds::Participant participant(dds::ResolveDomainConfig(std::nullopt));
    std::vector<dds::Topic> topics;
    topics.reserve(9);
    std::vector<std::unique_ptr<dds::RawWriter>> writers;
    testkit::ForEachWireType([&](auto tag) {
      using T = decltype(tag);
      topics.push_back(services::MakeTopic<T>(participant, services::TimeMode::kLockstep));
      writers.push_back(std::make_unique<dds::Writer<T>>(participant, topics.back()));
    });
    for (auto& w : writers) {
      if (!w->WaitForSubscribers(1, std::chrono::seconds(20))) {
        std::fprintf(stderr, "no subscriber on %s within 20 s\n", w->topic_name().c_str());
        return 1;
      }
    }
    size_t i = 0;
    testkit::ForEachWireType([&](auto tag) {
      using T = decltype(tag);
      auto& w = static_cast<dds::Writer<T>&>(*writers[i++]);
      // Command and status topics keep only the last 8 (1) samples per
      // writer: a burst longer than that is paced by acknowledgements, as a
      // real sender of commands would, so none is overwritten unsent.
      const bool shallow = services::TopicOf<T>::kInfo.kind != services::TopicKind::kStream;
      for (int seed = 0; seed < count; ++seed) {
        T sample;
        testkit::FillSample(sample, static_cast<uint64_t>(seed));
        w.Write(sample);
        if (shallow) dds::Check(dds_wait_for_acks(w.handle(), DDS_SECS(10)), "dds_wait_for_acks");
      }
    });
    for (auto& w : writers) dds::Check(dds_wait_for_acks(w->handle(), DDS_SECS(20)), "dds_wait_for_acks");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peer: %s\n", e.what());
    return 2;
  }
}
