// The real camera backend: cameras found by libcamera (0.0.3), behind CameraProvider / Camera.
// Supports: mono raw streams (R8, R10, R12, R16, CSI-2 packed RAW10/RAW12) as Mono8/Mono16, RGB888/BGR888
// (and XRGB/XBGR8888) as Rgb8; IMX296 external trigger via its sysfs trigger_mode; manual exposure and
// analogue gain where the camera lists the controls. Not supported: Bayer raw, YUV, multi-stream.
#pragma once

#include "facebooth/capture/camera.hpp"
#include "facebooth/capture/libcamera/camera_location.hpp"
#include "facebooth/core/result.hpp"

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace libcamera {
class CameraManager;
}

namespace facebooth::capture {

struct LibcameraProviderOptions {
  std::filesystem::path sysfsRoot = "/sys";  // where module parameters are read (tests point it elsewhere)
  std::vector<lc::LocationRule> locations;   // camera id substring -> "left"/"centre"/"right"
  std::size_t frameQueueCapacity = 64;       // frames a camera holds for waitFrame() before dropping (>= 1)
};

// Owns the process's libcamera::CameraManager (libcamera allows one per process: a second provider
// while one lives is Errc::Busy). Cameras it opened keep the manager alive, so they may outlive it.
// Not thread-safe: one owner thread.
class LibcameraProvider final : public CameraProvider {
 public:
  // Starts the CameraManager. Errc::Busy if another provider exists in this process; Errc::Io with
  // libcamera's errno if it cannot start; Errc::InvalidArgument for bad options.
  static Result<std::unique_ptr<LibcameraProvider>> create(LibcameraProviderOptions options = {});

  ~LibcameraProvider() override;  // stops the CameraManager once the last opened camera is gone too
  LibcameraProvider(const LibcameraProvider&) = delete;
  LibcameraProvider& operator=(const LibcameraProvider&) = delete;

  // Every camera libcamera sees: id, model (properties::Model), location (from options.locations).
  Result<std::vector<CameraInfo>> list() override;

  // Acquires the camera for exclusive use. Errc::NotFound for an unknown id (the message lists the ids
  // present, or says "no cameras found"); Errc::Busy if another process or camera object holds it.
  Result<std::unique_ptr<Camera>> open(const std::string& id) override;

 private:
  LibcameraProvider(std::shared_ptr<libcamera::CameraManager> manager, LibcameraProviderOptions options);

  std::shared_ptr<libcamera::CameraManager> manager_;
  LibcameraProviderOptions options_;
};

}  // namespace facebooth::capture
