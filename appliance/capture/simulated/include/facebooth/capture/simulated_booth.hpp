// The simulated booth's hardware: a projector and cameras that follow the edges of the mock GPIO chip, exactly
// as the real ones follow the board's lines, and render what they would see with sim::BoothRenderer.
//
// Supports: the board roles of firmware/board (projector enable + advance, one shared or one per-camera trigger,
// illumination LED), external-trigger cameras, frame sequence numbers and CLOCK_MONOTONIC timestamps.
// Models the projector as a DLP in pattern-sequence mode: switching it on rewinds the sequence; each rising edge
// of `advance` while on shows the next stored pattern; past the last one it shows black.
// Frames: a trigger while the illumination LED is on yields the colour texture frame (CV_8UC3 RGB: the booth's
// cameras are colour global-shutter sensors whose structured-light frames are read as luminance); otherwise a
// mono frame of whatever the projector shows (black when it is off or past its sequence).
// Threading: edges arrive on the sequencer's thread (kept short: a frame request is only queued); each camera
// renders in its own waitFrame() caller's thread, so the capture layer's per-camera threads render in parallel.
#pragma once

#include "facebooth/board/board_config.hpp"
#include "facebooth/capture/camera.hpp"
#include "facebooth/gpio/mock_chip.hpp"
#include "facebooth/simulator/booth_renderer.hpp"
#include "facebooth/structured_light/patterns.hpp"

#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace facebooth::capture {

// The simulated booth's board: firmware/board/boards/mock.json (built in), every line on the MockChip
// "facebooth-mock".
board::BoardConfig simulatedBoard();

struct SimulatedCameraParams {
  std::int64_t latencyNs = 30'000;  // trigger edge -> start of exposure, ns (IMX296: a few tens of µs)
};

class SimulatedBooth final : public CameraProvider {
 public:
  // renderer: the scene and the rig (camera i of the renderer = rig camera i); patterns: what the projector has
  // stored (must match the rig's projector size). board: the lines the booth follows (default simulatedBoard()),
  // created on a MockChip of this booth's own MockBackend. \throw InvalidInputError on a size mismatch or a board
  // whose trigger lines do not match the camera count (one shared line, or one per camera).
  SimulatedBooth(std::shared_ptr<const sim::BoothRenderer> renderer, sl::PatternSet patterns,
                 board::BoardConfig board = simulatedBoard(), SimulatedCameraParams params = {});
  ~SimulatedBooth() override;
  SimulatedBooth(const SimulatedBooth&) = delete;
  SimulatedBooth& operator=(const SimulatedBooth&) = delete;

  // The GPIO backend the sequencer must drive (its chips carry the board's lines), and the chip itself (for tests
  // and fault injection).
  gpio::MockBackend& gpio() { return *backend_; }
  std::shared_ptr<gpio::MockChip> chip() const { return chip_; }
  const board::BoardConfig& board() const { return board_; }
  const SimulatedCameraParams& cameraParams() const { return params_; }

  // CameraProvider: cameras "sim:<rig camera name>" (location = the name).
  Result<std::vector<CameraInfo>> list() override;
  Result<std::unique_ptr<Camera>> open(const std::string& id) override;

  // What the projector shows now: pattern index, -1 = nothing (off or not yet advanced), patternCount = past end.
  int shownPattern() const;

  struct Shared;  // state shared with the cameras (public for the implementation file only)

 private:
  void onEdge(const gpio::Edge& edge);

  std::shared_ptr<Shared> shared_;
  board::BoardConfig board_;
  SimulatedCameraParams params_;
  std::unique_ptr<gpio::MockBackend> backend_;
  std::shared_ptr<gpio::MockChip> chip_;
  int observer_ = 0;
};

}  // namespace facebooth::capture
