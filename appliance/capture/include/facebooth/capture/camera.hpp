// The camera interface: one small abstract class, backends behind it (libcamera/, simulated/).
#pragma once

#include "facebooth/core/result.hpp"

#include <opencv2/core.hpp>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace facebooth::capture {

enum class PixelFormat {
  Mono8,   // CV_8UC1, structured-light frames
  Mono16,  // CV_16UC1, 10/12-bit sensor data in the low bits
  Rgb8,    // CV_8UC3, R first: the texture frame
};

std::string_view pixelFormatName(PixelFormat format);

struct StreamConfig {
  int width = 1456;                         // pixels
  int height = 1088;                        // pixels
  PixelFormat format = PixelFormat::Mono8;
  bool externalTrigger = true;              // expose on the rising edge of the hardware trigger input
  double exposureUs = 8000;                 // µs; with an external trigger, the sensor's programmed exposure
  double analogueGain = 1.0;                // linear gain, 1 = unity
  int bufferCount = 6;                      // frames queued in the driver
};

// One frame as the backend delivers it.
struct Frame {
  std::uint64_t sequence = 0;  // the sensor's frame counter: consecutive unless frames were dropped
  // CLOCK_MONOTONIC time (ns) of a fixed point of the frame: the start of exposure for the simulated sensor, the
  // CSI-2 frame start for libcamera. The offset to the trigger edge is constant per sensor: MatchParams::latencyNs.
  std::int64_t timestampNs = 0;
  cv::Mat image;               // per the configured PixelFormat
};

struct CameraInfo {
  std::string id;     // stable id (libcamera: the camera's id string; simulated: "sim:left")
  std::string model;  // sensor model ("imx296", "simulated")
  std::string location;  // "left" / "centre" / "right" where known, else ""
};

// A camera. Not thread-safe: one owner thread configures, starts, waits and stops.
// Lifetime: the provider that opened it must outlive it.
class Camera {
 public:
  virtual ~Camera() = default;
  virtual const CameraInfo& info() const = 0;
  virtual bool supportsExternalTrigger() const = 0;
  // Validates and applies a stream configuration (allocates buffers). Only while stopped.
  virtual Status configure(const StreamConfig& config) = 0;
  // Arms the camera: with an external trigger, every trigger edge from now on yields a frame.
  virtual Status start() = 0;
  // The next delivered frame, in delivery order; Errc::Timeout when none arrives within `timeout`.
  virtual Result<Frame> waitFrame(std::chrono::milliseconds timeout) = 0;
  // Disarms and drops undelivered frames. Safe to call twice.
  virtual Status stop() = 0;
};

// Enumerates and opens cameras of one backend.
class CameraProvider {
 public:
  virtual ~CameraProvider() = default;
  // All cameras present; an empty list is not an error here (scan() reports "no cameras found").
  virtual Result<std::vector<CameraInfo>> list() = 0;
  virtual Result<std::unique_ptr<Camera>> open(const std::string& id) = 0;
};

}  // namespace facebooth::capture
