// Sequencer: executes a Schedule on the board's GPIO lines with absolute-deadline sleeps, times
// every edge, and drives the safe state on completion, on any fault and in its destructor.
//
// Real time: each edge waits with clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) for
//   deadline = max(start + nominal, measured time of each causal predecessor + gap)
// (see After in schedule.hpp), so lateness never shortens a settle time or an exposure. When
// permitted, the calling thread runs SCHED_FIFO during run() (and the process may mlockall);
// the report says whether that was granted; nothing fails when it was not.
//
// Safe state: projector_enable off, projector_advance low, every camera trigger low,
// illumination_led off. Faults (line busy, chip missing, write failure, an edge later than the
// board's tolerance, abort) stop the scan before the next edge; the lines are driven safe and
// released, and run() returns an Error naming the frame and the edge.
#pragma once

#include "facebooth/board/board_config.hpp"
#include "facebooth/gpio/line.hpp"
#include "facebooth/sequencer/schedule.hpp"

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace facebooth::sequencer {

// One executed edge.
struct EdgeRecord {
  std::size_t index = 0;  // into Schedule::edges
  EdgeKind kind = EdgeKind::ProjectorOn;
  Role role = Role::ProjectorEnable;
  int value = 0;
  int frame = -1;
  std::int64_t nominalNs = 0;   // start + nominal (CLOCK_MONOTONIC, ns)
  std::int64_t deadlineNs = 0;  // effective deadline after causal constraints (>= nominalNs)
  std::int64_t measuredNs = 0;  // timestamp the backend measured right after the write
  std::int64_t latenessNs = 0;  // measuredNs - deadlineNs (what the tolerance applies to)
};

// One frame as executed. Times are CLOCK_MONOTONIC ns; 0 = not reached (failed scan).
struct FrameRecord {
  int index = 0;
  FrameKind kind = FrameKind::Pattern;
  int pattern = -1;
  std::int64_t triggerNs = 0;      // the shared trigger rising edge: match camera frames with it
  std::int64_t exposureEndNs = 0;  // triggerNs + exposure
  std::int64_t stableBeginNs = 0;  // measured predecessor edges + settle
  std::int64_t stableEndNs = 0;    // measured edge that ends the stable scene
};

struct JitterStats {  // lateness of the edges of one scan (µs)
  std::size_t count = 0;
  double meanUs = 0;
  double medianUs = 0;
  double p99Us = 0;
  double maxUs = 0;
};

struct RealtimeStatus {
  bool schedFifo = false;     // SCHED_FIFO granted for the sequencing thread
  bool memoryLocked = false;  // mlockall granted
  std::string detail;         // why not, when not
};

struct ScanReport {
  std::string board;
  std::string backend;
  std::int64_t startNs = 0;  // scan time 0 (CLOCK_MONOTONIC)
  std::int64_t endNs = 0;    // after the last edge / the fault
  std::vector<EdgeRecord> edges;
  std::vector<FrameRecord> frames;
  JitterStats lateness;
  RealtimeStatus realtime;
  bool completed = false;
  std::string failure;  // Error::what() of a failed scan, "" otherwise
};

// Lateness statistics (µs) of the given edges. Percentiles: nearest rank.
JitterStats jitter(const std::vector<EdgeRecord>& edges);

struct SequencerOptions {
  bool tryRealtime = true;     // SCHED_FIFO for the calling thread during run(), when permitted
  int realtimePriority = 50;   // 1..99; below the kernel's IRQ threads (50 is their default too)
  bool lockMemory = false;     // mlockall(MCL_CURRENT | MCL_FUTURE) before the first edge
  std::int64_t startLeadUs = 2000;  // lines requested -> scan time 0 (lets the loop warm up)
};

struct RunControl {
  const std::atomic<bool>* abort = nullptr;  // checked before every edge; true = stop safely
  // Called on the sequencing thread after every edge (keep it short: it delays the next edge).
  std::function<void(const EdgeRecord&)> onEdge;
};

class Sequencer {
 public:
  Sequencer(gpio::GpioBackend& backend, board::BoardConfig board, SequencerOptions options = {});
  ~Sequencer();  // drives the safe state and releases the lines if any are still held
  Sequencer(const Sequencer&) = delete;
  Sequencer& operator=(const Sequencer&) = delete;

  // Requests the lines, runs the schedule, drives the safe state, releases the lines.
  // Errors: whatever requesting the lines gave (Busy, NotFound, ...), Io (a write failed),
  // DeadlineMissed (an edge later than board.tolerances.maxLatenessUs), Aborted; the message
  // names the frame and edge. lastReport() then holds the edges up to the fault.
  Result<ScanReport> run(const Schedule& schedule, const RunControl& control = {});

  // The report of the last run(), complete or partial.
  const ScanReport& lastReport() const { return report_; }
  const board::BoardConfig& board() const { return board_; }

 private:
  struct Groups;
  Status acquire();
  // Drives every held line to its safe value and releases it; returns the first failure.
  Status safeAndRelease();

  gpio::GpioBackend& backend_;
  board::BoardConfig board_;
  SequencerOptions options_;
  std::unique_ptr<Groups> groups_;
  ScanReport report_;
};

// Requests every line of the board, drives the safe state and releases the lines again — for
// start-up and for an operator's "lights off" command.
Status driveSafeState(gpio::GpioBackend& backend, const board::BoardConfig& board);

}  // namespace facebooth::sequencer
