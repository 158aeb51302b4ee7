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

TEST(TickGate, AHugeJumpIsRefusedUntilTheSourceConfirmsIt) {
  TickGate gate(1000);
  gate.Accept(22005);
  // One forged sample with the largest tick: refused, the gate stays.
  EXPECT_EQ(gate.Check(UINT64_MAX), TickGate::Verdict::kJump);
  EXPECT_FALSE(gate.ConfirmJump(UINT64_MAX));
  EXPECT_EQ(gate.JumpReason(UINT64_MAX),
            "tick: expected <= 22005 + 1000, got 18446744073709551615 (a jump: another source or a forged sample; "
            "taken after 10 consistent ticks)");
  EXPECT_EQ(gate.Check(22006), TickGate::Verdict::kNew);
  gate.Accept(22006);
  EXPECT_EQ(gate.Check(23006), TickGate::Verdict::kNew);  // within max_jump
  // A source that really moved on (e.g. after a long silence): taken at the 10th consistent tick.
  int confirmed_at = -1;
  for (int k = 0; k < 20 && confirmed_at < 0; ++k) {
    const uint64_t t = 500000 + static_cast<uint64_t>(k);
    ASSERT_EQ(gate.Check(t), TickGate::Verdict::kJump);
    if (gate.ConfirmJump(t)) confirmed_at = k;
  }
  EXPECT_EQ(confirmed_at, TickGate::kJumpConfirmations - 1);
  // Sparse forged samples interleaved with accepted ticks never confirm.
  TickGate g2(1000);
  g2.Accept(10);
  for (int k = 0; k < 50; ++k) {
    const uint64_t forged = 1000000 + static_cast<uint64_t>(k);
    ASSERT_EQ(g2.Check(forged), TickGate::Verdict::kJump);
    EXPECT_FALSE(g2.ConfirmJump(forged));
    g2.Accept(11 + static_cast<uint64_t>(k));
  }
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
