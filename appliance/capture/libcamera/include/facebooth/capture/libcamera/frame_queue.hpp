// A bounded, thread-safe queue of delivered frames (or errors) between the libcamera thread and the owner.
#pragma once

#include "facebooth/capture/camera.hpp"
#include "facebooth/core/result.hpp"

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>
#include <string>

namespace facebooth::capture::lc {

// Producer: the libcamera completion thread (push). Consumer: the camera's owner (pop, clear).
// Items come out in push order. When `capacity` items wait, further pushes are dropped and counted: the
// consumer receives, in their place, one Errc::DeadlineMissed error saying how many were dropped, so a
// slow consumer is told instead of silently losing frames.
class FrameQueue {
 public:
  // `name` prefixes the overflow message ("camera <id>"); capacity >= 1.
  FrameQueue(std::string name, std::size_t capacity);

  // Appends a frame or an error. Never blocks for longer than the lock. Thread-safe.
  void push(Result<Frame> item);

  // The oldest item, waiting up to `timeout` for one; std::nullopt when none arrived in time. Thread-safe.
  std::optional<Result<Frame>> pop(std::chrono::milliseconds timeout);

  // Drops every waiting item (and a pending overflow report); returns how many frames/errors were dropped.
  std::size_t clear();

  // Items waiting, an overflow report counting as one.
  std::size_t size() const;

  std::size_t capacity() const { return capacity_; }

 private:
  struct Entry {
    std::optional<Result<Frame>> item;  // empty: an overflow report for `dropped` items
    std::size_t dropped = 0;
  };

  std::string name_;
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<Entry> entries_;
  std::size_t items_ = 0;  // entries holding an item (reports excluded)
};

}  // namespace facebooth::capture::lc
