// Private: one libcamera camera behind the Camera interface (see provider.hpp for what is supported).
#pragma once

#include "facebooth/capture/camera.hpp"
#include "facebooth/capture/libcamera/frame_queue.hpp"
#include "facebooth/capture/libcamera/raw_unpack.hpp"
#include "facebooth/capture/libcamera/sensor_clock.hpp"
#include "facebooth/capture/libcamera/trigger_mode.hpp"
#include "mapped_buffer.hpp"

#include <libcamera/camera.h>
#include <libcamera/camera_manager.h>
#include <libcamera/framebuffer_allocator.h>
#include <libcamera/request.h>

#include <atomic>
#include <filesystem>
#include <map>
#include <memory>
#include <vector>

namespace facebooth::capture {

// Threads: the owner calls every public function; libcamera's CameraManager thread runs
// onRequestCompleted / onDisconnected, which touch only queue_ (thread-safe), the mappings (built in
// configure() and left alone while running), clock_ (that thread only while running) and running_.
// Ownership: holds the CameraManager (shared with the provider) and the acquired libcamera::Camera;
// the destructor stops, frees the requests, unmaps, frees the buffers and releases the camera.
class LibcameraCamera final : public Camera {
 public:
  // Acquires `camera`. Errc::Busy if another process (or another LibcameraCamera) holds it.
  static Result<std::unique_ptr<LibcameraCamera>> open(std::shared_ptr<libcamera::CameraManager> manager,
                                                       std::shared_ptr<libcamera::Camera> camera, CameraInfo info,
                                                       std::filesystem::path sysfsRoot, std::size_t queueCapacity);
  ~LibcameraCamera() override;
  LibcameraCamera(const LibcameraCamera&) = delete;
  LibcameraCamera& operator=(const LibcameraCamera&) = delete;

  const CameraInfo& info() const override { return info_; }
  // imx296 with the trigger_mode parameter present (on or off); every other sensor: false.
  bool supportsExternalTrigger() const override;
  // Picks a stream role and format for config.format, applies size and bufferCount and validates:
  // Errc::Unsupported when libcamera adjusts the size or format (message names requested and offered),
  // when no offered format fits, or when the trigger mode disagrees with config.externalTrigger;
  // Errc::InvalidArgument for non-positive values or exposure/gain outside the camera's range.
  // Then allocates and maps the buffers and creates one request per buffer. After any error the camera
  // is unconfigured (the previous configuration is gone too).
  Status configure(const StreamConfig& config) override;
  // Starts streaming with the configured exposure/gain and queues every request.
  Status start() override;
  // The next frame or delivered error (a failed frame, a disconnect, a queue overflow);
  // Errc::Timeout after `timeout`; Errc::InvalidArgument when not started.
  Result<Frame> waitFrame(std::chrono::milliseconds timeout) override;
  // Stops streaming (requests in flight are cancelled) and drops undelivered frames. Idempotent.
  Status stop() override;

 private:
  LibcameraCamera(std::shared_ptr<libcamera::CameraManager> manager, std::shared_ptr<libcamera::Camera> camera,
                  CameraInfo info, std::filesystem::path sysfsRoot, std::size_t queueCapacity);

  void onRequestCompleted(libcamera::Request* request);
  void onDisconnected();
  Result<Frame> frameOf(libcamera::Request* request);
  Status buildControls();
  void freeBuffers();

  std::shared_ptr<libcamera::CameraManager> manager_;  // declared first: destroyed last
  std::shared_ptr<libcamera::Camera> camera_;
  CameraInfo info_;
  std::filesystem::path sysfsRoot_;
  std::string name_;  // "camera <id>" for messages

  StreamConfig config_;
  bool configured_ = false;
  std::unique_ptr<libcamera::CameraConfiguration> cameraConfig_;
  libcamera::Stream* stream_ = nullptr;
  lc::MemoryLayout layout_ = lc::MemoryLayout::Gray8;
  std::size_t stride_ = 0;  // bytes
  std::unique_ptr<libcamera::FrameBufferAllocator> allocator_;
  std::map<const libcamera::FrameBuffer*, lc::MappedBuffer> mapped_;
  std::vector<std::unique_ptr<libcamera::Request>> requests_;
  libcamera::ControlList startControls_;

  std::atomic<bool> running_{false};
  lc::FrameQueue queue_;
  lc::SensorClock clock_ = lc::SensorClock::Unknown;
};

}  // namespace facebooth::capture
