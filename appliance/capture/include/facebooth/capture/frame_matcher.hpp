// Assigns each camera's delivered frames to the trigger edges that caused them.
#pragma once

#include "facebooth/capture/camera.hpp"
#include "facebooth/core/result.hpp"

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace facebooth::capture {

// A trigger edge as the sequencer measured it (CLOCK_MONOTONIC ns).
struct TriggerEvent {
  int index = 0;            // frame index in the scan (0-based, the order of the schedule)
  std::int64_t timeNs = 0;  // measured time of the shared trigger edge
};

struct MatchParams {
  std::int64_t latencyNs = 0;          // expected frame timestamp − trigger time (sensor-specific), ns
  std::int64_t toleranceNs = 3'000'000;  // accepted |deviation| from the expected timestamp, ns
};

// Returns one frame per trigger, in trigger order. Frames are matched by timestamp (nearest within
// tolerance) and checked by sequence number: two frames for one trigger, a frame no trigger explains,
// a trigger without a frame, or a sequence gap across matched frames (a dropped frame) is an error
// naming the camera and the trigger index. Complexity O(n log n).
Result<std::vector<Frame>> matchFrames(std::span<const TriggerEvent> triggers, std::vector<Frame> frames,
                                       const MatchParams& params, std::string_view cameraName);

}  // namespace facebooth::capture
