#include "facebooth/capture/simulated_booth.hpp"

#include "facebooth/core/error.hpp"
#include "mock_board.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cassert>
#include <condition_variable>
#include <deque>
#include <set>

namespace facebooth::capture {
namespace {

bool sameLine(const gpio::Edge& e, const gpio::LineSpec& l) { return e.chip == l.chip && e.offset == l.offset; }

// One exposure the sensor was triggered for, with the scene state at the trigger edge.
struct Exposure {
  std::uint64_t sequence = 0;
  std::int64_t timestampNs = 0;
  int pattern = -1;  // what the projector showed (-1 or >= count: black)
  bool projectorOn = false;
  bool led = false;
};

}  // namespace

struct SimulatedBooth::Shared {
  std::shared_ptr<const sim::BoothRenderer> renderer;
  sl::PatternSet patterns;
  cv::Mat black;

  std::mutex mutex;
  // Scene state, updated by the edge observer.
  bool projectorOn = false;
  int pattern = -1;
  bool led = false;
  // Per camera: armed flag, next sequence number, queued exposures, and a wake-up.
  struct Cam {
    bool open = false;
    bool armed = false;
    std::uint64_t nextSequence = 0;
    std::deque<Exposure> queue;
    std::condition_variable cv;
  };
  std::vector<Cam> cams;
};

namespace {

class SimulatedCamera final : public Camera {
 public:
  SimulatedCamera(std::shared_ptr<SimulatedBooth::Shared> shared, int index, CameraInfo info,
                  const calib::DeviceModel& device)
      : shared_(std::move(shared)), index_(index), info_(std::move(info)), device_(device) {}

  ~SimulatedCamera() override {
    (void)stop();
    std::lock_guard lock(shared_->mutex);
    shared_->cams[index_].open = false;
  }

  const CameraInfo& info() const override { return info_; }
  bool supportsExternalTrigger() const override { return true; }

  Status configure(const StreamConfig& config) override {
    if (started_) return makeError(Errc::InvalidArgument, "camera " + info_.id + ": configure while started");
    if (config.width != device_.width || config.height != device_.height)
      return makeError(Errc::Unsupported, "camera " + info_.id + ": the simulated sensor is " +
                                              std::to_string(device_.width) + "x" + std::to_string(device_.height) +
                                              ", not " + std::to_string(config.width) + "x" +
                                              std::to_string(config.height));
    if (config.format == PixelFormat::Mono16 && shared_->renderer->params().bitDepth != 10)
      return makeError(Errc::Unsupported, "camera " + info_.id + ": mono16 needs the simulator's bitDepth 10");
    if (config.format == PixelFormat::Mono8 && shared_->renderer->params().bitDepth != 8)
      return makeError(Errc::Unsupported, "camera " + info_.id + ": mono8 needs the simulator's bitDepth 8");
    if (!config.externalTrigger)
      return makeError(Errc::Unsupported, "camera " + info_.id + ": the booth's cameras run on the hardware trigger");
    try {
      shared_->renderer->prepare(index_);  // the per-camera ray casting, done before the scan starts
    } catch (const std::exception& e) {
      return makeError(Errc::HardwareFault, "camera " + info_.id + ": simulator failed: " + e.what());
    }
    config_ = config;
    configured_ = true;
    return {};
  }

  Status start() override {
    if (!configured_) return makeError(Errc::InvalidArgument, "camera " + info_.id + ": start before configure");
    std::lock_guard lock(shared_->mutex);
    auto& cam = shared_->cams[index_];
    cam.queue.clear();
    cam.armed = true;
    started_ = true;
    return {};
  }

  Result<Frame> waitFrame(std::chrono::milliseconds timeout) override {
    Exposure exposure;
    {
      std::unique_lock lock(shared_->mutex);
      auto& cam = shared_->cams[index_];
      if (!cam.armed) return makeError(Errc::InvalidArgument, "camera " + info_.id + ": waitFrame while stopped");
      if (!cam.cv.wait_for(lock, timeout, [&] { return !cam.queue.empty() || !cam.armed; }) || cam.queue.empty())
        return makeError(Errc::Timeout, "camera " + info_.id + ": no frame within " +
                                            std::to_string(timeout.count()) + " ms (no trigger edge arrived)");
      exposure = cam.queue.front();
      cam.queue.pop_front();
    }
    Frame frame;
    frame.sequence = exposure.sequence;
    frame.timestampNs = exposure.timestampNs;
    try {
      const auto& r = *shared_->renderer;
      const int frameIndex = static_cast<int>(exposure.sequence);
      if (exposure.led) {
        frame.image = r.renderTexture(index_, frameIndex);
      } else {
        const bool showing = exposure.projectorOn && exposure.pattern >= 0 &&
                             exposure.pattern < static_cast<int>(shared_->patterns.size());
        frame.image = r.renderPattern(index_, showing ? shared_->patterns.images[exposure.pattern] : shared_->black,
                                      frameIndex);
      }
    } catch (const std::exception& e) {
      return makeError(Errc::HardwareFault, "camera " + info_.id + ": simulator failed: " + e.what());
    }
    return frame;
  }

  Status stop() override {
    std::lock_guard lock(shared_->mutex);
    auto& cam = shared_->cams[index_];
    cam.armed = false;
    cam.queue.clear();
    cam.cv.notify_all();
    started_ = false;
    return {};
  }

 private:
  std::shared_ptr<SimulatedBooth::Shared> shared_;
  int index_;
  CameraInfo info_;
  calib::DeviceModel device_;
  StreamConfig config_;
  bool configured_ = false;
  bool started_ = false;
};

}  // namespace

board::BoardConfig simulatedBoard() {
  auto board = board::parseBoard(kMockBoardJson, "firmware/board/boards/mock.json (built in)");
  assert(board.ok() && "the built-in mock board is checked by the tests");
  return *board;
}

SimulatedBooth::SimulatedBooth(std::shared_ptr<const sim::BoothRenderer> renderer, sl::PatternSet patterns,
                               board::BoardConfig board, SimulatedCameraParams params)
    : shared_(std::make_shared<Shared>()), board_(std::move(board)), params_(params) {
  if (!renderer) throw InvalidInputError("simulated booth: no renderer");
  const auto& rig = renderer->rig();
  if (patterns.size() == 0) throw InvalidInputError("simulated booth: the projector has no patterns");
  if (patterns.params.width != rig.projector.width || patterns.params.height != rig.projector.height)
    throw InvalidInputError("simulated booth: patterns are " + std::to_string(patterns.params.width) + "x" +
                            std::to_string(patterns.params.height) + ", the projector is " +
                            std::to_string(rig.projector.width) + "x" + std::to_string(rig.projector.height));
  const std::size_t triggers = board_.cameraTriggers.size();
  if (triggers != 1 && triggers != rig.cameras.size())
    throw InvalidInputError("simulated booth: board '" + board_.name + "' has " + std::to_string(triggers) +
                            " camera trigger lines for " + std::to_string(rig.cameras.size()) +
                            " cameras (want one shared line or one per camera)");
  if (const Status s = board::validate(board_); !s.ok()) throw InvalidInputError(s.error().what());

  shared_->renderer = std::move(renderer);
  shared_->patterns = std::move(patterns);
  shared_->black = cv::Mat::zeros(rig.projector.height, rig.projector.width, CV_8UC1);
  shared_->cams = std::vector<Shared::Cam>(rig.cameras.size());

  // Every line of the board on chips of our own backend; the chip is big enough for the highest offset.
  backend_ = std::make_unique<gpio::MockBackend>();
  std::set<std::string> chips;
  unsigned maxOffset = 0;
  for (const auto& l : board_.allLines()) {
    chips.insert(l.chip);
    maxOffset = std::max(maxOffset, l.offset);
  }
  if (chips.size() != 1)
    throw InvalidInputError("simulated booth: board '" + board_.name + "' spreads its lines over " +
                            std::to_string(chips.size()) + " chips; the simulated booth has one");
  chip_ = backend_->addChip(*chips.begin(), std::max(8U, maxOffset + 1));
  observer_ = chip_->addObserver([this](const gpio::Edge& e) { onEdge(e); });
}

SimulatedBooth::~SimulatedBooth() { chip_->removeObserver(observer_); }

void SimulatedBooth::onEdge(const gpio::Edge& e) {
  std::lock_guard lock(shared_->mutex);
  if (sameLine(e, board_.projectorEnable)) {
    shared_->projectorOn = e.value != 0;
    if (shared_->projectorOn) shared_->pattern = -1;  // switching on rewinds the sequence
  } else if (sameLine(e, board_.projectorAdvance)) {
    if (e.value && shared_->projectorOn)
      shared_->pattern = std::min<int>(shared_->pattern + 1, static_cast<int>(shared_->patterns.size()));
  } else if (sameLine(e, board_.illuminationLed)) {
    shared_->led = e.value != 0;
  } else {
    for (std::size_t t = 0; t < board_.cameraTriggers.size(); ++t) {
      if (!sameLine(e, board_.cameraTriggers[t]) || !e.value) continue;
      // One shared line triggers every camera; otherwise line t triggers camera t.
      const std::size_t first = board_.cameraTriggers.size() == 1 ? 0 : t;
      const std::size_t last = board_.cameraTriggers.size() == 1 ? shared_->cams.size() : t + 1;
      for (std::size_t c = first; c < last; ++c) {
        auto& cam = shared_->cams[c];
        if (!cam.armed) continue;  // a disarmed sensor ignores its trigger input
        cam.queue.push_back({cam.nextSequence++, e.tNs + params_.latencyNs, shared_->pattern, shared_->projectorOn,
                             shared_->led});
        cam.cv.notify_all();
      }
    }
  }
}

int SimulatedBooth::shownPattern() const {
  std::lock_guard lock(shared_->mutex);
  return shared_->projectorOn ? shared_->pattern : -1;
}

Result<std::vector<CameraInfo>> SimulatedBooth::list() {
  std::vector<CameraInfo> out;
  for (const auto& dev : shared_->renderer->rig().cameras) out.push_back({"sim:" + dev.name, "simulated", dev.name});
  return out;
}

Result<std::unique_ptr<Camera>> SimulatedBooth::open(const std::string& id) {
  const auto& cams = shared_->renderer->rig().cameras;
  std::string present;
  for (std::size_t c = 0; c < cams.size(); ++c) {
    const std::string cid = "sim:" + cams[c].name;
    present += (present.empty() ? "" : ", ") + cid;
    if (cid != id) continue;
    std::lock_guard lock(shared_->mutex);
    if (shared_->cams[c].open) return makeError(Errc::Busy, "camera " + id + " is already open");
    shared_->cams[c].open = true;
    return std::unique_ptr<Camera>(
        new SimulatedCamera(shared_, static_cast<int>(c), {cid, "simulated", cams[c].name}, cams[c]));
  }
  return makeError(Errc::NotFound, "no camera '" + id + "' (present: " + present + ")");
}

}  // namespace facebooth::capture
