// Every wire type written by one process (idl_roundtrip_peer) and read by
// this one over DDS on loopback: each sample must equal, byte for byte, the
// sample this process fills from the same seed.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstring>
#include <map>
#include <memory>
#include <thread>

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

// toehold-operator writes a command only once the reader it is for has
// matched (its role in the reader's user_data), not when any reader has: a
// recorder alone does not do for a resume, the robot seam's reader does.
TEST(OperatorCommand, TheOperatorWaitsForTheReaderItsCommandIsFor) {
  dds::Participant participant(dds::ResolveDomainConfig(std::nullopt));
  auto topic = services::MakeTopic<toehold_msg_OperatorCommand>(participant, services::TimeMode::kRealtime);
  dds::Reader<toehold_msg_OperatorCommand> recorder(participant, topic);
  {
    testkit::ChildProcess op({testkit::BinaryPath("toehold-operator"), "--realtime", "--resume", "--wait", "2"});
    const auto status = op.Wait(std::chrono::seconds(20));
    ASSERT_TRUE(status.has_value()) << op.ReadLog();
    EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 4) << op.ReadLog();
    EXPECT_NE(op.ReadLog().find("expected a reader of the robot seam (toehold-plant or a bridge) (user_data "
                                "'toehold.robot_seam') within 2.0 s, got 1 readers, none with that role"),
              std::string::npos)
        << op.ReadLog();
  }
  toehold_msg_OperatorCommand got{};
  EXPECT_FALSE(recorder.Take(got)) << "a resume written with no robot seam to take it";

  dds::Reader<toehold_msg_OperatorCommand> robot(participant, topic,
                                                 dds::Qos::RoleReader(topic.profile(), services::kRobotSeamRole));
  testkit::ChildProcess op({testkit::BinaryPath("toehold-operator"), "--realtime", "--resume"});
  const auto status = op.Wait(std::chrono::seconds(20));
  ASSERT_TRUE(status.has_value()) << op.ReadLog();
  EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0) << op.ReadLog();
  // The operator saw the role (its writer matched both readers, one with it), and the robot got the resume.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  bool resumed = false;
  while (!resumed && std::chrono::steady_clock::now() < deadline) {
    while (robot.Take(got)) resumed = resumed || got.action == toehold_msg_OPERATOR_RESUME;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(resumed) << op.ReadLog();

  // The count itself, in one process: a writer sees one reader with the role among two.
  dds::Writer<toehold_msg_OperatorCommand> writer(participant, topic);
  ASSERT_TRUE(writer.WaitForSubscribers(2, std::chrono::seconds(5)));
  EXPECT_EQ(writer.MatchedSubscriptionsWithRole(services::kRobotSeamRole), 1u);
  EXPECT_EQ(writer.MatchedSubscriptionsWithRole(services::kPlannerRole), 0u);
  EXPECT_TRUE(writer.WaitForSubscriberRole(services::kRobotSeamRole, std::chrono::milliseconds(100)));
  EXPECT_FALSE(writer.WaitForSubscriberRole(services::kPlannerRole, std::chrono::milliseconds(100)));
}

}  // namespace
