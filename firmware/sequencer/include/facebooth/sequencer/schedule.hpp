// schedule(): every edge of one scan with its nominal time, and every frame's windows — pure,
// no hardware, so the timing can be checked (and drawn) without a board.
#pragma once

#include "facebooth/board/board_config.hpp"
#include "facebooth/sequencer/scan_timing.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace facebooth::sequencer {

using board::Role;

// "Not before edge `edge` + gapUs": the causal constraint an edge (or a window bound) has on an
// earlier edge. The sequencer applies it to MEASURED times, so a late advance also delays the
// trigger that depends on it: the exposure stays inside the projector's stable window even when
// the machine is loaded (the lateness is reported, and beyond the board's tolerance it aborts).
struct After {
  std::size_t edge = 0;
  std::int64_t gapUs = 0;
};

enum class EdgeKind {
  ProjectorOn, ProjectorOff, AdvanceRise, AdvanceFall, TriggerRise, TriggerFall, LedOn, LedOff,
};
std::string_view edgeKindName(EdgeKind kind);

struct ScheduledEdge {
  EdgeKind kind = EdgeKind::ProjectorOn;
  Role role = Role::ProjectorEnable;
  int value = 0;               // logical value written (1 = asserted)
  std::int64_t nominalUs = 0;  // from the scan's start
  int frame = -1;              // frame the edge belongs to; -1 = projector power on/off
  std::vector<After> after;    // causal constraints (indices of earlier edges)
};

enum class FrameKind { Pattern, Texture };

struct Window {
  std::int64_t beginUs = 0;  // inclusive
  std::int64_t endUs = 0;    // exclusive
};

struct FrameSchedule {
  int index = 0;     // capture order (the capture layer's trigger index)
  FrameKind kind = FrameKind::Pattern;
  int pattern = -1;  // pattern k for a pattern frame, -1 for the texture frame
  std::size_t triggerEdge = 0;     // the ONE trigger rising edge shared by all cameras
  std::int64_t exposureUs = 0;     // exposure length from the trigger's rising edge
  Window exposure;                 // nominal [trigger, trigger + exposure)
  // The scene is stable (pattern shown and settled, or projector dark and LED settled) from
  // max(edge + gap over stableBegin) to the time of stableEndEdge.
  Window stable;                   // nominal
  std::vector<After> stableBegin;
  std::size_t stableEndEdge = 0;
};

struct Schedule {
  ScanTiming timing;
  std::vector<ScheduledEdge> edges;   // sorted by nominal time (ties: causal order)
  std::vector<FrameSchedule> frames;  // in capture order
  std::int64_t durationUs = 0;        // start -> last camera readout done
};

// Lists every edge and frame of one scan:
//   [texture before] → projector on → warm-up → N × (advance ↑, settle, trigger ↑, exposure,
//   readout) → [texture after: projector off (or advance to dark), LED on, LED settle, trigger,
//   exposure, LED off] → projector off.
// Errors: InvalidArgument from validate(timing). O(patternCount).
Result<Schedule> schedule(const ScanTiming& timing);

}  // namespace facebooth::sequencer
