// Tick discipline shared by the services and toehold-sim (no DDS): which
// input tick is new, repeated or stale, and samples kept by tick.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace toehold::services {

// The lockstep tick discipline of a service that answers each input tick
// once: a repeated tick (the chain re-sent it for a late joiner) is answered
// again from the cached output, an older one is refused and counted.
class TickGate {
 public:
  enum class Verdict { kNew, kRepeat, kStale };
  Verdict Check(uint64_t tick) const {
    if (!have_ || tick > last_) return Verdict::kNew;
    return tick == last_ ? Verdict::kRepeat : Verdict::kStale;
  }
  void Accept(uint64_t tick) {
    have_ = true;
    last_ = tick;
  }
  bool have() const { return have_; }
  uint64_t last() const { return last_; }
  std::string StaleReason(uint64_t tick) const {
    return "tick: expected > " + std::to_string(last_) + ", got " + std::to_string(tick) + " (stale or out of order)";
  }

 private:
  bool have_ = false;
  uint64_t last_ = 0;
};

// Samples kept by tick (header.tick), oldest first, in storage reserved once:
// putting, finding and erasing never allocate. A sample of a tick already
// held replaces it; when full, the oldest goes (or the new one, if older).
template <class T>
class TickBuffer {
 public:
  explicit TickBuffer(size_t capacity) : capacity_(capacity) { items_.reserve(capacity); }
  void Put(const T& sample) {
    auto it = LowerBound(sample.header.tick);
    if (it != items_.end() && it->header.tick == sample.header.tick) {
      *it = sample;
      return;
    }
    if (items_.size() == capacity_) {
      if (it == items_.begin()) return;
      items_.erase(items_.begin());
      it = LowerBound(sample.header.tick);
    }
    items_.insert(it, sample);
  }
  const T* Find(uint64_t tick) const {
    auto it = std::lower_bound(items_.begin(), items_.end(), tick, [](const T& a, uint64_t k) { return a.header.tick < k; });
    return it != items_.end() && it->header.tick == tick ? &*it : nullptr;
  }
  void EraseBefore(uint64_t tick) { items_.erase(items_.begin(), LowerBound(tick)); }
  bool empty() const { return items_.empty(); }
  size_t size() const { return items_.size(); }
  const T& oldest() const { return items_.front(); }
  const T& newest() const { return items_.back(); }
  void PopOldest() { items_.erase(items_.begin()); }
  void clear() { items_.clear(); }

 private:
  typename std::vector<T>::iterator LowerBound(uint64_t tick) {
    return std::lower_bound(items_.begin(), items_.end(), tick, [](const T& a, uint64_t k) { return a.header.tick < k; });
  }
  size_t capacity_;
  std::vector<T> items_;
};

}  // namespace toehold::services
