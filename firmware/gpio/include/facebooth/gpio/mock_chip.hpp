// MockChip / MockBackend: an in-process GPIO chip that records every edge, lets observers react
// to edges synchronously (the simulated projector and cameras), and injects faults.
//
// Supports: any number of named chips with N lines each, bulk requests with the same semantics
// as the kernel (a requested line is busy for every other request until released), per-line
// active-low, read-back, edge log with write ids and CLOCK_MONOTONIC timestamps.
// Fault injection: a line held by a foreign consumer, a missing chip, a write failing on the
// k-th edge of a line, an artificial delay before the k-th edge of a line (deadline misses).
// Does not model: electrical behaviour, input lines, edge events, open-drain/bias flags.
//
// Thread safety: all members may be called from any thread. Observers run synchronously on
// the writing thread, after the write and its timestamp, without the chip's lock held (they may
// call back into the chip); they must be quick, as they run inside the sequencer's timing loop.
#pragma once

#include "facebooth/gpio/line.hpp"

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace facebooth::gpio {

using EdgeObserver = std::function<void(const Edge&)>;

class MockChip {
 public:
  // A chip called `name` (the string LineSpec::chip must match) with `lineCount` lines, all
  // unrequested and electrically low.
  MockChip(std::string name, unsigned lineCount);

  const std::string& name() const { return name_; }
  unsigned lineCount() const { return lineCount_; }

  // Electrical level of a line now (0/1); nullopt for an offset the chip does not have.
  std::optional<int> level(unsigned offset) const;
  // Consumer label of whoever holds the line ("" = free); nullopt for a bad offset.
  std::optional<std::string> holder(unsigned offset) const;

  // Every edge since construction or the last clearEdges(), in write order.
  std::vector<Edge> edges() const;
  void clearEdges();

  // Observers are called for every edge, in registration order. Returns an id for removal.
  int addObserver(EdgeObserver observer);
  void removeObserver(int id);

  // Fault: the line is held by `consumer` (another process) until releaseBusy(). Requests that
  // include it fail with Busy naming the consumer.
  void setBusy(unsigned offset, std::string consumer);
  void releaseBusy(unsigned offset);

  // Fault: counting from now, the k-th edge (k >= 1) attempted on `offset` fails with Errc::Io;
  // the failing write changes no line (like a failed ioctl). One-shot.
  void failOnEdge(unsigned offset, int k);

  // Fault: counting from now, the write carrying the k-th edge on `offset` first sleeps `delay`
  // (as if the bus or the kernel stalled), so its timestamp is late. One-shot.
  void delayOnEdge(unsigned offset, int k, std::chrono::nanoseconds delay);

  // Drops all armed write faults and foreign holders.
  void clearFaults();

  // --- used by MockBackend's line groups ---
  // Claims the lines for `specs` or explains why not. Sets them to `levels` (electrical).
  Status claim(std::span<const LineSpec> specs, std::span<const int> levels);
  void unclaim(std::span<const LineSpec> specs);
  // One bulk write of electrical levels; returns the timestamp after the write.
  Result<std::int64_t> write(std::span<const LineSpec> specs, std::span<const int> levels);

 private:
  struct Line {
    int level = 0;
    std::string holder;       // our requester's consumer label
    std::string foreignHolder;  // injected busy
    int edgeCount = 0;        // edges attempted since the fault counters were armed
    std::optional<int> failAt;
    std::optional<int> delayAt;
    std::chrono::nanoseconds delay{0};
  };

  // Applies electrical levels as one write (caller holds mutex_), logs the edges it made into
  // edges_ and `out`, and returns the timestamp taken right after.
  std::int64_t applyLocked(std::span<const LineSpec> specs, std::span<const int> levels,
                           std::vector<Edge>& out);
  void notify(const std::vector<Edge>& edges);

  const std::string name_;
  const unsigned lineCount_;
  mutable std::mutex mutex_;
  std::vector<Line> lines_;
  std::vector<Edge> edges_;
  std::uint64_t nextWrite_ = 1;
  std::map<int, EdgeObserver> observers_;
  int nextObserver_ = 1;
};

// A backend over a set of MockChips, looked up by name.
class MockBackend final : public GpioBackend {
 public:
  MockBackend() = default;

  // Creates (or returns the existing) chip called `name`.
  std::shared_ptr<MockChip> addChip(const std::string& name, unsigned lineCount);
  // Fault: the chip disappears (unplugged / driver not loaded); requests fail with NotFound.
  // Groups already requested keep working on the chip object they hold.
  void removeChip(const std::string& name);
  std::shared_ptr<MockChip> chip(const std::string& name) const;

  std::string_view name() const override { return "mock"; }
  Result<std::unique_ptr<LineGroup>> requestOutputs(std::span<const LineSpec> lines,
                                                    std::span<const int> initial) override;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<MockChip>> chips_;
};

}  // namespace facebooth::gpio
