// The prefix cache's bookkeeping (PrefixCache, declared in episode.hpp): bounded LRU
// storage of the states an episode stores at its weld rebuilds, and its hit counts.
// What is stored and looked up, and under which key, is Simulator::run_reference's
// (episode.cpp).
#include "episode.hpp"

namespace evohum {

size_t PrefixCache::capacity() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return capacity_;
}

void PrefixCache::set_capacity(size_t entries) {
  std::lock_guard<std::mutex> lock(mutex_);
  capacity_ = entries;
  evict_locked();
}

std::shared_ptr<const PrefixCache::Entry> PrefixCache::find(const Key& key) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = index_.find(key);
  if (it == index_.end()) return nullptr;
  lru_.splice(lru_.begin(), lru_, it->second);
  return it->second->second;
}

void PrefixCache::store(const Key& key, std::shared_ptr<const Entry> entry) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (capacity_ == 0) return;
  auto it = index_.find(key);
  if (it != index_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second);
    return;
  }
  lru_.emplace_front(key, std::move(entry));
  index_[key] = lru_.begin();
  ++stats_.stored;
  evict_locked();
}

void PrefixCache::evict_locked() {
  while (lru_.size() > capacity_) {
    index_.erase(lru_.back().first);
    lru_.pop_back();
  }
}

void PrefixCache::count(bool resumed, int64_t steps_skipped) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.episodes;
  if (resumed) ++stats_.resumed;
  stats_.steps_skipped += steps_skipped;
}

PrefixCacheStats PrefixCache::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  PrefixCacheStats s = stats_;
  s.entries = static_cast<int64_t>(lru_.size());
  return s;
}

void PrefixCache::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  lru_.clear();
  index_.clear();
  stats_ = PrefixCacheStats{};
}

}  // namespace evohum
