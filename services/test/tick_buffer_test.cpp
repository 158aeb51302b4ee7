// TickGate, RealtimeCommandGate and TickBuffer: the tick discipline the service mains and the robot seam share.
#include <gtest/gtest.h>

#include "toehold/services/service.hpp"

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

// A lockstep chain answers every tick in order: only the next one is new, and
// a run of consecutive ticks ahead (forged, or a corrupt counter) is never
// taken as the source moving on (the fuzz test's first stall: one forged
// robot_state 636 ticks ahead, inside the realtime window, made every real
// one stale).
TEST(TickGate, LockstepTakesOnlyTheNextTickAndNeverAJump) {
  TickGate gate = TickGate::Lockstep();
  EXPECT_EQ(gate.Check(7), TickGate::Verdict::kNew);  // the first, whatever it is (a late joiner)
  gate.Accept(7);
  EXPECT_EQ(gate.Check(8), TickGate::Verdict::kNew);
  EXPECT_EQ(gate.Check(7), TickGate::Verdict::kRepeat);
  EXPECT_EQ(gate.Check(6), TickGate::Verdict::kStale);
  EXPECT_EQ(gate.Check(9), TickGate::Verdict::kJump);
  EXPECT_EQ(gate.JumpReason(9),
            "tick: expected 8 (lockstep: the next tick), got 9 (ahead: another source or a forged sample)");
  for (uint64_t t = 643; t < 663; ++t) {
    ASSERT_EQ(gate.Check(t), TickGate::Verdict::kJump);
    EXPECT_FALSE(gate.ConfirmJump(t)) << t;
  }
  EXPECT_EQ(gate.Check(8), TickGate::Verdict::kNew);
}

TEST(StreamSource, TakesTheFirstWriterAndAnotherOnlyOnceTheSourceIsGone) {
  StreamSource source;
  bool matched = true;
  auto still_matched = [&](uint64_t) { return matched; };
  EXPECT_TRUE(source.Admit(11, still_matched));
  EXPECT_TRUE(source.Admit(11, still_matched));
  EXPECT_EQ(source.changes(), 0u);  // the first source is no change
  EXPECT_FALSE(source.Admit(22, still_matched));
  EXPECT_EQ(source.changes(), 0u);  // a refused writer is none either
  EXPECT_EQ(source.Reason(22),
            "writer: expected the stream's source 11, got 22 (a second writer on the topic: a replay, "
            "another stack or a forged sample)");
  matched = false;  // the source went away (a restarted plant): the next writer heard takes its place
  EXPECT_TRUE(source.Admit(22, still_matched));
  EXPECT_EQ(source.changes(), 1u);  // the caller starts its stream again
  matched = true;
  EXPECT_FALSE(source.Admit(11, still_matched));
  EXPECT_TRUE(source.Admit(22, still_matched));
  EXPECT_EQ(source.changes(), 1u);
}

TEST(RealtimeCommandGate, RefusesOldCommandsAndRearmsOnlyAfterAStreak) {
  RealtimeCommandGate gate(20, 10);
  // The robot at tick 100: a command for tick 79 is 21 ticks behind.
  EXPECT_EQ(gate.MinTick(100), 80u);
  EXPECT_NE(gate.Reason(79, 100).find("expected >= 80"), std::string::npos) << gate.Reason(79, 100);
  EXPECT_NE(gate.Reason(79, 100).find("at most 20 ticks behind the robot's 100"), std::string::npos);
  EXPECT_EQ(gate.MinTick(5), 0u) << "no underflow near the start";
  // Disarmed at the start (safe mode until a controller speaks): ten in a row arm it.
  EXPECT_FALSE(gate.armed());
  for (uint64_t k = 100; k < 109; ++k) EXPECT_FALSE(gate.Admit(k)) << k;
  EXPECT_TRUE(gate.Admit(109));
  EXPECT_TRUE(gate.armed());
  EXPECT_EQ(gate.MinTick(110), 110u) << "newer than the last admitted";
  EXPECT_EQ(gate.MinTick(200), 180u) << "and at most 20 behind";
  // Safe mode disarms; a refusal during re-arming restarts the streak.
  gate.Disarm();
  for (uint64_t k = 200; k < 205; ++k) EXPECT_FALSE(gate.Admit(k));
  gate.Refuse();
  EXPECT_EQ(gate.streak(), 0);
  for (uint64_t k = 205; k < 214; ++k) EXPECT_FALSE(gate.Admit(k)) << k;
  EXPECT_TRUE(gate.Admit(214));
  // Once armed, a refused sample does not disarm (the watchdog does).
  gate.Refuse();
  EXPECT_TRUE(gate.armed());
}

// A watchdog's safe mode latches only when a resume is required; the
// operator's resume releases it once, and says whether it did.
TEST(FaultLatch, HoldsAWatchdogTripUntilTheOperatorResumes) {
  FaultLatch off;
  off.Trip("no valid joint_command for 20 ms");
  EXPECT_FALSE(off.latched()) << "not required: valid commands re-arm the robot as before";
  EXPECT_FALSE(off.Resume());

  FaultLatch latch(true);
  EXPECT_FALSE(latch.latched()) << "nothing happened yet";
  latch.Trip("lockstep: no valid joint_command for tick 301 within 100 ms");
  latch.Trip("a second trip while latched");
  EXPECT_TRUE(latch.latched());
  EXPECT_EQ(latch.why(), "lockstep: no valid joint_command for tick 301 within 100 ms") << "the first cause is kept";
  EXPECT_TRUE(latch.Resume());
  EXPECT_FALSE(latch.latched());
  EXPECT_FALSE(latch.Resume()) << "a second resume releases nothing";
  latch.Trip("again");
  EXPECT_TRUE(latch.latched()) << "it latches again on the next fault";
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

// The hot path's latency histogram: percentiles to the 1 us bin, the max exact.
TEST(LatencyHistogram, PercentilesToTheMicrosecondAndTheExactMaximum) {
  LatencyHistogram h;
  EXPECT_EQ(h.PercentileUs(0.5), 0.0);
  for (int us = 1; us <= 100; ++us) h.Add(us - 0.5);  // 0.5, 1.5, ..., 99.5
  h.Add(123456.0);                                    // beyond the last bin: counted there, the max stays exact
  EXPECT_EQ(h.count(), 101u);
  EXPECT_DOUBLE_EQ(h.PercentileUs(0.5), 51.0);    // the 51st of 101 is 50.5 us, in bin [50, 51)
  EXPECT_DOUBLE_EQ(h.PercentileUs(0.99), 100.0);  // the 100th: 99.5 us
  EXPECT_DOUBLE_EQ(h.PercentileUs(1.0), 123456.0);
  EXPECT_DOUBLE_EQ(h.max_us(), 123456.0);
  h.Add(std::nan(""));  // a clock that went wrong counts as 0, never corrupts the bins
  EXPECT_EQ(h.count(), 102u);
}

}  // namespace
}  // namespace toehold::services
