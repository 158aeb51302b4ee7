// Every wire type written by one process (idl_roundtrip_peer) and read by
// this one over DDS on loopback: each sample must equal, byte for byte, the
// sample this process fills from the same seed.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstring>
#include <map>
#include <memory>

#include "../fixtures/child_process.hpp"
#include "../fixtures/sample_fill.hpp"
#include "wire_types.hpp"

using namespace toehold;

namespace {

constexpr int kCount = 5;

TEST(IdlRoundTrip, EveryTypeCrossesProcessesUnchanged) {
  dds::Participant participant(dds::ResolveDomainConfig(std::nullopt));
  dds::WaitSet waitset(participant);
  std::vector<dds::Topic> topics;
  topics.reserve(9);
  std::vector<std::unique_ptr<dds::RawReader>> readers;
  testkit::ForEachWireType([&](auto tag) {
    using T = decltype(tag);
    topics.push_back(services::MakeTopic<T>(participant, services::TimeMode::kLockstep));
    readers.push_back(std::make_unique<dds::Reader<T>>(participant, topics.back()));
    waitset.AttachReader(*readers.back(), static_cast<dds_attach_t>(readers.size()));
  });

  testkit::ChildProcess peer({testkit::BinaryPath("idl_roundtrip_peer"), "--count", std::to_string(kCount)});

  std::map<std::string, int> received;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  auto all_done = [&] {
    for (auto& r : readers)
      if (received[r->topic_name()] < kCount) return false;
    return true;
  };
  while (!all_done() && std::chrono::steady_clock::now() < deadline) {
    waitset.Wait(std::chrono::milliseconds(200));
    size_t i = 0;
    testkit::ForEachWireType([&](auto tag) {
      using T = decltype(tag);
      auto& reader = static_cast<dds::Reader<T>&>(*readers[i++]);
      T got;
      std::memset(&got, 0, sizeof got);
      while (reader.Take(got)) {
        int& n = received[reader.topic_name()];
        T expected;
        testkit::FillSample(expected, static_cast<uint64_t>(n));
        EXPECT_EQ(0, std::memcmp(&got, &expected, sizeof(T)))
            << reader.topic_name() << ": sample " << n << " differs from what was published";
        ++n;
        std::memset(&got, 0, sizeof got);
      }
    });
  }
  for (auto& r : readers) EXPECT_EQ(received[r->topic_name()], kCount) << r->topic_name();
  const auto status = peer.Wait(std::chrono::seconds(25));
  ASSERT_TRUE(status.has_value()) << "peer did not finish: " << peer.ReadLog();
  EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0) << peer.ReadLog();
}

}  // namespace
