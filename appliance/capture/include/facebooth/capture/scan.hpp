// scan(): one structured-light scan — the sequencer drives the board's lines, every camera's frames are collected
// in parallel, matched to the trigger edges and assembled into a CaptureSet. The same code runs the real booth
// (gpiod + libcamera) and the simulated one (mock chip + simulated cameras).
#pragma once

#include "facebooth/board/board_config.hpp"
#include "facebooth/capture/camera.hpp"
#include "facebooth/capture/capture_set.hpp"
#include "facebooth/capture/frame_matcher.hpp"
#include "facebooth/core/progress.hpp"
#include "facebooth/core/result.hpp"
#include "facebooth/gpio/line.hpp"
#include "facebooth/sequencer/scan_timing.hpp"
#include "facebooth/sequencer/sequencer.hpp"

#include <atomic>
#include <chrono>
#include <string>
#include <vector>

namespace facebooth::capture {

struct ScanRequest {
  board::BoardConfig board;               // the lines to drive
  sequencer::ScanTiming timing;           // patternCount is set from `patterns`; the texture frame per timing
  sequencer::SequencerOptions sequencerOptions;
  sl::PatternSet patterns;                // what the projector has stored (recorded in the capture set)
  calib::Rig rig;                         // recorded in the capture set; cameras[i] ↔ cameraIds[i]
  std::vector<std::string> cameraIds;     // provider ids, in the rig's camera order
  StreamConfig stream;                    // size = each rig camera's; exposure = timing's
  MatchParams match;                      // trigger → frame timestamp latency and tolerance
  std::chrono::milliseconds frameTimeout{3000};  // per frame, after its trigger (covers readout and transfer)
  const std::atomic<bool>* abort = nullptr;      // operator's stop: the scan ends in the safe state
  ProgressFn progress;                    // "sequence" (edges done) and "frames" (frames received)
  std::string source = "booth";           // CaptureSet::source
};

// Runs one scan. Errors (no exceptions): no cameras found / camera missing (NotFound), a camera busy, a stream
// the camera cannot do (Unsupported), the sequencer's faults (Busy, NotFound, Io, DeadlineMissed, Aborted — the
// lines are already in the safe state), a camera's timeout or a frame that does not match its trigger
// (Timeout, HardwareFault). Cameras are stopped in every case. The capture set's metadata holds the sequencer
// report ("sequence"), the timing ("timing") and the board name.
Result<CaptureSet> scan(gpio::GpioBackend& gpio, CameraProvider& cameras, const ScanRequest& request);

}  // namespace facebooth::capture
