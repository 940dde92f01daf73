#include "libcamera_camera.hpp"

#include "facebooth/core/log.hpp"
#include "format_map.hpp"

#include <libcamera/control_ids.h>
#include <libcamera/controls.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>
#include <utility>

namespace facebooth::capture {

namespace {

constexpr int kMaxBufferCount = 32;

std::string errnoText(int negativeErrno) { return std::strerror(-negativeErrno); }

std::string sizeText(unsigned width, unsigned height) { return std::to_string(width) + "x" + std::to_string(height); }

std::string numberText(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Sizes libcamera lists for `format`, for an "it offers" message (at most 8).
std::string offeredSizes(const libcamera::StreamConfiguration& sc, const libcamera::PixelFormat& format) {
  const std::vector<libcamera::Size> sizes = sc.formats().sizes(format);
  if (sizes.empty()) {
    const libcamera::SizeRange range = sc.formats().range(format);
    return range.max.isNull() ? std::string("none listed") : "up to " + range.max.toString();
  }
  std::string out;
  for (std::size_t i = 0; i < sizes.size() && i < 8; ++i) out += (i ? ", " : "") + sizes[i].toString();
  if (sizes.size() > 8) out += ", ...";
  return out;
}

}  // namespace

Result<std::unique_ptr<LibcameraCamera>> LibcameraCamera::open(std::shared_ptr<libcamera::CameraManager> manager,
                                                               std::shared_ptr<libcamera::Camera> camera,
                                                               CameraInfo info, std::filesystem::path sysfsRoot,
                                                               std::size_t queueCapacity) {
  const int ret = camera->acquire();
  if (ret == -EBUSY)
    return makeError(Errc::Busy, "camera " + info.id +
                                     " is in use by another process or camera object; close the other user "
                                     "(rpicam-/libcamera- apps, another facebooth) and retry");
  if (ret < 0) return makeError(Errc::Io, "camera " + info.id + ": cannot acquire it: " + errnoText(ret));
  return std::unique_ptr<LibcameraCamera>(new LibcameraCamera(std::move(manager), std::move(camera), std::move(info),
                                                              std::move(sysfsRoot), queueCapacity));
}

LibcameraCamera::LibcameraCamera(std::shared_ptr<libcamera::CameraManager> manager,
                                 std::shared_ptr<libcamera::Camera> camera, CameraInfo info,
                                 std::filesystem::path sysfsRoot, std::size_t queueCapacity)
    : manager_(std::move(manager)),
      camera_(std::move(camera)),
      info_(std::move(info)),
      sysfsRoot_(std::move(sysfsRoot)),
      name_("camera " + info_.id),
      queue_(name_, queueCapacity) {
  camera_->requestCompleted.connect(this, &LibcameraCamera::onRequestCompleted);
  camera_->disconnected.connect(this, &LibcameraCamera::onDisconnected);
}

LibcameraCamera::~LibcameraCamera() {
  if (Status s = stop(); !s) logger("capture")->warn("{}", s.error().message);
  camera_->requestCompleted.disconnect(this);
  camera_->disconnected.disconnect(this);
  freeBuffers();
  cameraConfig_.reset();
  if (const int ret = camera_->release(); ret < 0)
    logger("capture")->warn("{}: release failed: {}", name_, errnoText(ret));
}

bool LibcameraCamera::supportsExternalTrigger() const {
  return lc::triggerState(info_.model, sysfsRoot_).mode != lc::TriggerMode::NotSupported;
}

void LibcameraCamera::freeBuffers() {
  requests_.clear();
  mapped_.clear();
  if (allocator_ && stream_) allocator_->free(stream_);
  allocator_.reset();
  stream_ = nullptr;
  configured_ = false;
}

Status LibcameraCamera::configure(const StreamConfig& config) {
  if (running_) return makeError(Errc::InvalidArgument, name_ + ": configure() while started; stop() first");
  freeBuffers();  // from here on a failure leaves the camera unconfigured
  if (config.width <= 0 || config.height <= 0)
    return makeError(Errc::InvalidArgument,
                     name_ + ": the size " + sizeText(config.width, config.height) + " must be positive");
  if (config.bufferCount < 1 || config.bufferCount > kMaxBufferCount)
    return makeError(Errc::InvalidArgument, name_ + ": bufferCount " + std::to_string(config.bufferCount) +
                                                " must be 1.." + std::to_string(kMaxBufferCount));
  if (!(config.exposureUs > 0) || !(config.analogueGain > 0))
    return makeError(Errc::InvalidArgument, name_ + ": exposure (" + numberText(config.exposureUs) + " µs) and gain (" +
                                                numberText(config.analogueGain) + ") must be positive");
  if (Status s = lc::checkTriggerMode(lc::triggerState(info_.model, sysfsRoot_), config.externalTrigger, name_); !s)
    return s;

  const std::string wanted = std::string(pixelFormatName(config.format));

  // A role whose stream offers a format we can unpack.
  std::unique_ptr<libcamera::CameraConfiguration> cc;
  std::optional<libcamera::PixelFormat> chosen;
  std::vector<libcamera::PixelFormat> offered;
  for (libcamera::StreamRole role : lc::candidateRoles(config.format)) {
    auto candidate = camera_->generateConfiguration({role});
    if (!candidate || candidate->empty()) continue;
    const std::vector<libcamera::PixelFormat> formats = candidate->at(0).formats().pixelformats();
    offered.insert(offered.end(), formats.begin(), formats.end());
    if ((chosen = lc::chooseFormat(config.format, formats))) {
      cc = std::move(candidate);
      break;
    }
  }
  if (!cc)
    return makeError(Errc::Unsupported, name_ + " offers no format this backend turns into " + wanted + " (it offers " +
                                            lc::formatNames(offered) + "; usable: " +
                                            lc::formatNames(lc::preferredFormats(config.format)) + ")");

  libcamera::StreamConfiguration& sc = cc->at(0);
  const libcamera::Size size(static_cast<unsigned>(config.width), static_cast<unsigned>(config.height));
  sc.pixelFormat = *chosen;
  sc.size = size;
  sc.bufferCount = static_cast<unsigned>(config.bufferCount);
  const std::string requested = size.toString() + " " + chosen->toString();
  switch (cc->validate()) {
    case libcamera::CameraConfiguration::Invalid:
      return makeError(Errc::Unsupported, name_ + " rejects " + requested + " (sizes for " + chosen->toString() +
                                              ": " + offeredSizes(sc, *chosen) + ")");
    case libcamera::CameraConfiguration::Adjusted:
      // Only size or format changes mean the sensor cannot do it; a changed buffer count, stride or
      // colour space does not alter the frames.
      if (sc.size != size || sc.pixelFormat != *chosen)
        return makeError(Errc::Unsupported, name_ + " cannot deliver " + requested + ": libcamera offers " +
                                                sc.size.toString() + " " + sc.pixelFormat.toString() + " instead (sizes for " +
                                                chosen->toString() + ": " + offeredSizes(sc, *chosen) + ")");
      logger("capture")->info("{}: libcamera adjusted the stream to {} ({} buffers)", name_, sc.toString(),
                              sc.bufferCount);
      break;
    case libcamera::CameraConfiguration::Valid: break;
  }
  if (const int ret = camera_->configure(cc.get()); ret < 0)
    return makeError(Errc::Io, name_ + ": configuring " + requested + " failed: " + errnoText(ret));

  stream_ = sc.stream();
  layout_ = *lc::memoryLayout(sc.pixelFormat);
  stride_ = sc.stride ? sc.stride : lc::minRowBytes(layout_, config.width);
  cameraConfig_ = std::move(cc);

  allocator_ = std::make_unique<libcamera::FrameBufferAllocator>(camera_);
  if (const int ret = allocator_->allocate(stream_); ret < 0) {
    freeBuffers();
    return makeError(Errc::Io, name_ + ": cannot allocate " + std::to_string(config.bufferCount) +
                                   " frame buffers: " + errnoText(ret));
  }
  const auto& buffers = allocator_->buffers(stream_);
  for (std::size_t i = 0; i < buffers.size(); ++i) {
    libcamera::FrameBuffer* buffer = buffers[i].get();
    Result<lc::MappedBuffer> mapped = lc::MappedBuffer::map(*buffer, name_);
    if (!mapped) {
      Error e = mapped.error();
      freeBuffers();
      return e;
    }
    mapped_.emplace(buffer, std::move(mapped).value());
    std::unique_ptr<libcamera::Request> request = camera_->createRequest(i);
    if (!request) {
      freeBuffers();
      return makeError(Errc::Io, name_ + ": cannot create a capture request");
    }
    if (const int ret = request->addBuffer(stream_, buffer); ret < 0) {
      freeBuffers();
      return makeError(Errc::Io, name_ + ": cannot attach a buffer to a request: " + errnoText(ret));
    }
    requests_.push_back(std::move(request));
  }
  config_ = config;
  if (Status s = buildControls(); !s) {
    freeBuffers();
    return s;
  }
  configured_ = true;
  logger("capture")->info("{}: configured {} as {}, stride {} B, {} buffers, {} trigger", name_, requested, wanted,
                          stride_, buffers.size(), config.externalTrigger ? "external" : "free-running");
  return {};
}

Status LibcameraCamera::buildControls() {
  const libcamera::ControlInfoMap& infos = camera_->controls();
  startControls_ = libcamera::ControlList(infos);
  auto log = logger("capture");

  if (auto it = infos.find(libcamera::controls::AeEnable.id()); it != infos.end())
    startControls_.set(libcamera::controls::AeEnable, false);

  if (auto it = infos.find(libcamera::controls::ExposureTime.id()); it != infos.end()) {
    const libcamera::ControlInfo& info = it->second;
    const auto us = static_cast<std::int32_t>(std::lround(config_.exposureUs));
    if (info.min().type() == libcamera::ControlTypeInteger32 && info.max().type() == libcamera::ControlTypeInteger32) {
      const std::int32_t lo = info.min().get<std::int32_t>();
      const std::int32_t hi = info.max().get<std::int32_t>();
      if (hi > lo && (us < lo || us > hi))
        return makeError(Errc::InvalidArgument, name_ + ": exposure " + std::to_string(us) +
                                                    " µs is outside the camera's range " + std::to_string(lo) + ".." +
                                                    std::to_string(hi) + " µs");
    }
    startControls_.set(libcamera::controls::ExposureTime, us);
  } else {
    log->info("{}: no ExposureTime control; the exposure stays the camera's own", name_);
  }

  if (auto it = infos.find(libcamera::controls::AnalogueGain.id()); it != infos.end()) {
    const libcamera::ControlInfo& info = it->second;
    const auto gain = static_cast<float>(config_.analogueGain);
    if (info.min().type() == libcamera::ControlTypeFloat && info.max().type() == libcamera::ControlTypeFloat) {
      const float lo = info.min().get<float>();
      const float hi = info.max().get<float>();
      if (hi > lo && (gain < lo || gain > hi))
        return makeError(Errc::InvalidArgument, name_ + ": analogue gain " + numberText(gain) +
                                                    " is outside the camera's range " + numberText(lo) + ".." +
                                                    numberText(hi));
    }
    startControls_.set(libcamera::controls::AnalogueGain, gain);
  } else {
    log->info("{}: no AnalogueGain control; the gain stays the camera's own", name_);
  }
  return {};
}

Status LibcameraCamera::start() {
  if (!configured_) return makeError(Errc::InvalidArgument, name_ + ": start() before a successful configure()");
  if (running_) return makeError(Errc::InvalidArgument, name_ + ": start() while already started");
  // The driver reads trigger_mode when streaming starts: check again, it may have changed since configure().
  if (Status s = lc::checkTriggerMode(lc::triggerState(info_.model, sysfsRoot_), config_.externalTrigger, name_); !s)
    return s;
  queue_.clear();
  clock_ = lc::SensorClock::Unknown;
  if (const int ret = camera_->start(&startControls_); ret < 0)
    return makeError(Errc::Io, name_ + ": cannot start streaming: " + errnoText(ret));
  running_ = true;  // before queueing: completions may arrive at once
  for (auto& request : requests_) {
    request->reuse(libcamera::Request::ReuseBuffers);
    if (const int ret = camera_->queueRequest(request.get()); ret < 0) {
      Error e = makeError(Errc::Io, name_ + ": cannot queue a capture request: " + errnoText(ret));
      (void)stop();
      return e;
    }
  }
  return {};
}

Result<Frame> LibcameraCamera::waitFrame(std::chrono::milliseconds timeout) {
  if (!running_) return makeError(Errc::InvalidArgument, name_ + " is not started; call start() first");
  std::optional<Result<Frame>> item = queue_.pop(timeout);
  if (!item) {
    const std::string ms = std::to_string(timeout.count());
    if (config_.externalTrigger)
      return makeError(Errc::Timeout,
                       name_ + ": no frame within " + ms + " ms — is the trigger wired and trigger_mode on?");
    return makeError(Errc::Timeout, name_ + ": no frame within " + ms + " ms while free-running");
  }
  return std::move(*item);
}

Status LibcameraCamera::stop() {
  if (!running_.exchange(false)) {
    queue_.clear();
    return {};
  }
  const int ret = camera_->stop();  // completes every request in flight (cancelled) before returning
  const std::size_t dropped = queue_.clear();
  if (dropped) logger("capture")->debug("{}: stop() dropped {} undelivered frame(s)", name_, dropped);
  if (ret < 0) return makeError(Errc::Io, name_ + ": stopping the stream failed: " + errnoText(ret));
  return {};
}

// libcamera thread.
void LibcameraCamera::onRequestCompleted(libcamera::Request* request) {
  const lc::ClockSample now = lc::sampleClocks();  // first: the frame's age is measured against it
  if (request->status() == libcamera::Request::RequestCancelled) {
    if (running_) queue_.push(makeError(Errc::HardwareFault, name_ + ": a capture request was cancelled while streaming"));
    return;
  }
  Result<Frame> frame = frameOf(request);
  if (frame) {
    // Convert with the clock told by the first frames; see sensor_clock.hpp.
    const std::int64_t raw = frame->timestampNs;
    if (clock_ == lc::SensorClock::Unknown) {
      clock_ = lc::classifyTimestamp(raw, now);
      if (clock_ != lc::SensorClock::Unknown)
        logger("capture")->info("{}: sensor timestamps are {}{}", name_, lc::sensorClockName(clock_),
                                clock_ == lc::SensorClock::Monotonic ? "" : ", converted to CLOCK_MONOTONIC");
      else
        logger("capture")->warn("{}: frame timestamp {} ns fits no clock; passed on unconverted", name_, raw);
    }
    frame->timestampNs = lc::toMonotonicNs(raw, clock_, now);
  }
  queue_.push(std::move(frame));
  if (!running_) return;
  request->reuse(libcamera::Request::ReuseBuffers);
  if (const int ret = camera_->queueRequest(request); ret < 0 && running_)
    queue_.push(makeError(Errc::Io, name_ + ": cannot requeue a capture request: " + errnoText(ret)));
}

// libcamera thread.
Result<Frame> LibcameraCamera::frameOf(libcamera::Request* request) {
  libcamera::FrameBuffer* buffer = request->findBuffer(stream_);
  if (!buffer) return makeError(Errc::HardwareFault, name_ + ": a completed request carries no buffer");
  const libcamera::FrameMetadata& md = buffer->metadata();
  if (md.status != libcamera::FrameMetadata::FrameSuccess)
    return makeError(Errc::HardwareFault, name_ + ": frame " + std::to_string(md.sequence) +
                                              (md.status == libcamera::FrameMetadata::FrameCancelled
                                                   ? " was cancelled by the driver"
                                                   : " failed: the driver reported a buffer error"));
  auto it = mapped_.find(buffer);
  if (it == mapped_.end()) return makeError(Errc::HardwareFault, name_ + ": a completed buffer is not one of ours");
  std::span<const std::uint8_t> data = it->second.plane(0);
  if (!md.planes().empty() && md.planes()[0].bytesused > 0 && md.planes()[0].bytesused < data.size())
    data = data.first(md.planes()[0].bytesused);

  Result<cv::Mat> image = lc::unpackImage(lc::RawImage{data, config_.width, config_.height, stride_, layout_},
                                          config_.format);
  if (!image)
    return makeError(image.error().code, name_ + ", frame " + std::to_string(md.sequence) + ": " + image.error().message);

  Frame frame;
  frame.sequence = md.sequence;
  const std::optional<std::int64_t> sensorTs = request->metadata().get(libcamera::controls::SensorTimestamp);
  frame.timestampNs = sensorTs ? *sensorTs : static_cast<std::int64_t>(md.timestamp);
  frame.image = std::move(image).value();
  return frame;
}

// libcamera thread.
void LibcameraCamera::onDisconnected() {
  queue_.push(makeError(Errc::HardwareFault, name_ + " was disconnected (cable, power or driver); reopen it"));
}

}  // namespace facebooth::capture
