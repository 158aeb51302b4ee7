// TickGate and TickBuffer: the lockstep tick discipline the service mains share.
#include "toehold/services/service.hpp"

#include <gtest/gtest.h>

namespace toehold::services {
namespace {

struct Sample {
  struct {
    uint64_t tick = 0;
  } header;
  int value = 0;
};

Sample At(uint64_t tick, int value) {
  Sample s;
  s.header.tick = tick;
  s.value = value;
  return s;
}

TEST(TickGate, NewRepeatAndStaleTicks) {
  TickGate gate;
  EXPECT_EQ(gate.Check(5), TickGate::Verdict::kNew);
  gate.Accept(5);
  EXPECT_EQ(gate.Check(5), TickGate::Verdict::kRepeat);
  EXPECT_EQ(gate.Check(4), TickGate::Verdict::kStale);
  EXPECT_EQ(gate.Check(6), TickGate::Verdict::kNew);
  EXPECT_EQ(gate.StaleReason(4), "tick: expected > 5, got 4 (stale or out of order)");
}

TEST(TickBuffer, KeepsTicksOrderedReplacesRepeatsAndDropsTheOldestWhenFull) {
  TickBuffer<Sample> b(3);
  b.Put(At(7, 1));
  b.Put(At(5, 2));
  b.Put(At(6, 3));
  EXPECT_EQ(b.oldest().header.tick, 5u);
  EXPECT_EQ(b.newest().header.tick, 7u);
  b.Put(At(6, 4));  // same tick: replaced
  ASSERT_NE(b.Find(6), nullptr);
  EXPECT_EQ(b.Find(6)->value, 4);
  EXPECT_EQ(b.size(), 3u);
  b.Put(At(8, 5));  // full: tick 5 goes
  EXPECT_EQ(b.oldest().header.tick, 6u);
  EXPECT_EQ(b.Find(5), nullptr);
  b.Put(At(2, 6));  // full and older than everything kept: not taken
  EXPECT_EQ(b.Find(2), nullptr);
  b.EraseBefore(8);
  EXPECT_EQ(b.size(), 1u);
  EXPECT_EQ(b.oldest().value, 5);
  b.PopOldest();
  EXPECT_TRUE(b.empty());
}

}  // namespace
}  // namespace toehold::services
