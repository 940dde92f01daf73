#include "facebooth/capture/libcamera/provider.hpp"

#include "facebooth/core/log.hpp"
#include "libcamera_camera.hpp"

#include <libcamera/camera.h>
#include <libcamera/camera_manager.h>
#include <libcamera/property_ids.h>

#include <cstring>
#include <mutex>
#include <utility>

namespace facebooth::capture {

namespace {

// libcamera aborts the process on a second CameraManager; this turns that into Errc::Busy.
std::mutex gManagerMutex;
bool gManagerAlive = false;

std::string locationPropertyName(const libcamera::ControlList& properties) {
  const std::optional<std::int32_t> loc = properties.get(libcamera::properties::Location);
  if (!loc) return "unset";
  switch (*loc) {
    case libcamera::properties::CameraLocationFront: return "front";
    case libcamera::properties::CameraLocationBack: return "back";
    case libcamera::properties::CameraLocationExternal: return "external";
    default: return std::to_string(*loc);
  }
}

}  // namespace

Result<std::unique_ptr<LibcameraProvider>> LibcameraProvider::create(LibcameraProviderOptions options) {
  if (Status s = lc::validateLocationRules(options.locations); !s) return s.error();
  if (options.frameQueueCapacity < 1)
    return makeError(Errc::InvalidArgument, "LibcameraProvider: frameQueueCapacity must be at least 1");

  std::lock_guard lock(gManagerMutex);
  if (gManagerAlive)
    return makeError(Errc::Busy,
                     "a libcamera CameraManager already runs in this process (libcamera allows one): destroy the "
                     "other LibcameraProvider and the cameras it opened first");
  auto manager = std::make_unique<libcamera::CameraManager>();
  if (const int ret = manager->start(); ret < 0)
    return makeError(Errc::Io, std::string("the libcamera CameraManager did not start: ") + std::strerror(-ret));
  gManagerAlive = true;
  std::shared_ptr<libcamera::CameraManager> shared(manager.release(), [](libcamera::CameraManager* m) {
    m->stop();
    delete m;
    std::lock_guard l(gManagerMutex);
    gManagerAlive = false;
  });
  logger("capture")->debug("libcamera {} started, {} camera(s)", libcamera::CameraManager::version(),
                           shared->cameras().size());
  return std::unique_ptr<LibcameraProvider>(new LibcameraProvider(std::move(shared), std::move(options)));
}

LibcameraProvider::LibcameraProvider(std::shared_ptr<libcamera::CameraManager> manager,
                                     LibcameraProviderOptions options)
    : manager_(std::move(manager)), options_(std::move(options)) {}

LibcameraProvider::~LibcameraProvider() = default;

Result<std::vector<CameraInfo>> LibcameraProvider::list() {
  std::vector<CameraInfo> out;
  for (const std::shared_ptr<libcamera::Camera>& cam : manager_->cameras()) {
    CameraInfo info;
    info.id = cam->id();
    info.model = cam->properties().get(libcamera::properties::Model).value_or("");
    info.location = lc::cameraLocation(info.id, options_.locations);
    logger("capture")->debug("camera {}: model '{}', libcamera location {}, booth location '{}'", info.id, info.model,
                             locationPropertyName(cam->properties()), info.location);
    out.push_back(std::move(info));
  }
  return out;
}

Result<std::unique_ptr<Camera>> LibcameraProvider::open(const std::string& id) {
  std::shared_ptr<libcamera::Camera> cam = manager_->get(id);
  if (!cam) {
    const std::vector<std::shared_ptr<libcamera::Camera>> present = manager_->cameras();
    if (present.empty())
      return makeError(Errc::NotFound, "camera '" + id +
                                           "' not found: no cameras found (check the ribbon cables, the "
                                           "camera dtoverlay in config.txt and that /dev/media* exist)");
    std::string ids;
    for (const auto& c : present) ids += (ids.empty() ? "" : ", ") + c->id();
    return makeError(Errc::NotFound, "camera '" + id + "' not found; cameras present: " + ids);
  }
  CameraInfo info;
  info.id = cam->id();
  info.model = cam->properties().get(libcamera::properties::Model).value_or("");
  info.location = lc::cameraLocation(info.id, options_.locations);
  Result<std::unique_ptr<LibcameraCamera>> opened =
      LibcameraCamera::open(manager_, std::move(cam), std::move(info), options_.sysfsRoot, options_.frameQueueCapacity);
  if (!opened) return opened.error();
  return std::unique_ptr<Camera>(std::move(opened).value());
}

}  // namespace facebooth::capture
