#include "facebooth/capture/libcamera/frame_queue.hpp"

#include <cassert>
#include <utility>

namespace facebooth::capture::lc {

FrameQueue::FrameQueue(std::string name, std::size_t capacity) : name_(std::move(name)), capacity_(capacity) {
  assert(capacity_ >= 1 && "FrameQueue capacity must be at least 1");
}

void FrameQueue::push(Result<Frame> item) {
  {
    std::lock_guard lock(mutex_);
    if (items_ < capacity_) {
      entries_.push_back(Entry{std::move(item), 0});
      ++items_;
    } else if (!entries_.back().item) {
      ++entries_.back().dropped;  // a report already ends the queue: it counts this drop too
    } else {
      entries_.push_back(Entry{std::nullopt, 1});  // reports take no slot: at most one per run of drops
    }
  }
  ready_.notify_one();
}

std::optional<Result<Frame>> FrameQueue::pop(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!ready_.wait_for(lock, timeout, [this] { return !entries_.empty(); })) return std::nullopt;
  Entry entry = std::move(entries_.front());
  entries_.pop_front();
  if (entry.item) {
    --items_;
    return std::move(entry.item);
  }
  return Result<Frame>(makeError(Errc::DeadlineMissed,
                                 name_ + ": " + std::to_string(entry.dropped) +
                                     " frame(s) dropped because " + std::to_string(capacity_) +
                                     " frames were already waiting; call waitFrame() more often"));
}

std::size_t FrameQueue::clear() {
  std::lock_guard lock(mutex_);
  std::size_t dropped = 0;
  for (const Entry& e : entries_) dropped += e.item ? 1 : e.dropped;
  entries_.clear();
  items_ = 0;
  return dropped;
}

std::size_t FrameQueue::size() const {
  std::lock_guard lock(mutex_);
  return entries_.size();
}

}  // namespace facebooth::capture::lc
