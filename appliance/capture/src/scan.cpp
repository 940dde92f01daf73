#include "facebooth/capture/scan.hpp"

#include "facebooth/core/log.hpp"
#include "facebooth/sequencer/report_json.hpp"
#include "facebooth/sequencer/schedule.hpp"

#include <opencv2/imgproc.hpp>

#include <memory>
#include <mutex>
#include <optional>
#include <thread>

namespace facebooth::capture {
namespace {

// Collects `count` frames from one camera on its own thread.
struct Collector {
  Camera* camera = nullptr;
  std::size_t count = 0;
  std::vector<Frame> frames;
  std::optional<Error> error;
  std::thread thread;
};

}  // namespace

Result<CaptureSet> scan(gpio::GpioBackend& gpio, CameraProvider& provider, const ScanRequest& req) {
  auto log = logger("capture");
  if (req.cameraIds.size() != req.rig.cameras.size())
    return makeError(Errc::InvalidArgument, std::to_string(req.cameraIds.size()) + " camera ids for " +
                                                std::to_string(req.rig.cameras.size()) + " rig cameras");
  if (req.patterns.size() == 0) return makeError(Errc::InvalidArgument, "the pattern set is empty");

  auto present = provider.list();
  if (!present) return present.error();
  if (present->empty()) return makeError(Errc::NotFound, "no cameras found");

  sequencer::ScanTiming timing = req.timing;
  timing.patternCount = static_cast<int>(req.patterns.size());
  auto schedule = sequencer::schedule(timing);
  if (!schedule) return schedule.error();
  const std::size_t frameCount = schedule->frames.size();

  // Open, configure and arm every camera before the first edge.
  std::vector<std::unique_ptr<Camera>> cams;
  auto stopAll = [&] {
    for (auto& c : cams)
      if (c) (void)c->stop();
  };
  for (std::size_t i = 0; i < req.cameraIds.size(); ++i) {
    auto cam = provider.open(req.cameraIds[i]);
    if (!cam) return cam.error();
    StreamConfig cfg = req.stream;
    cfg.width = req.rig.cameras[i].width;
    cfg.height = req.rig.cameras[i].height;
    cfg.exposureUs = static_cast<double>(timing.exposureUs);
    if (Status s = (*cam)->configure(cfg); !s.ok()) return s.error();
    cams.push_back(std::move(*cam));
  }
  for (auto& c : cams)
    if (Status s = c->start(); !s.ok()) {
      stopAll();
      return s.error();
    }

  // Collectors run while the sequencer drives the lines (a real camera has only a few buffers).
  std::atomic<bool> cancel{false};
  std::atomic<std::size_t> received{0};
  std::mutex progressMutex;
  auto reportProgress = [&](std::string_view stage, double f) {
    std::lock_guard lock(progressMutex);
    report(req.progress, stage, f);
  };
  std::vector<Collector> collectors(cams.size());
  for (std::size_t i = 0; i < cams.size(); ++i) {
    Collector& col = collectors[i];
    col.camera = cams[i].get();
    col.count = frameCount;
    col.thread = std::thread([&col, &cancel, &received, &reportProgress, frameCount, n = cams.size(),
                              timeout = req.frameTimeout] {
      while (col.frames.size() < col.count) {
        if (cancel) {
          col.error = makeError(Errc::Aborted, "camera " + col.camera->info().id + ": scan cancelled");
          return;
        }
        auto f = col.camera->waitFrame(timeout);
        if (!f) {
          col.error = f.error();
          return;
        }
        col.frames.push_back(std::move(*f));
        reportProgress("frames", double(++received) / double(frameCount * n));
      }
    });
  }
  auto joinAll = [&] {
    for (auto& c : collectors)
      if (c.thread.joinable()) c.thread.join();
  };

  sequencer::Sequencer seq(gpio, req.board, req.sequencerOptions);
  sequencer::RunControl control;
  control.abort = req.abort;
  const std::size_t edgeCount = schedule->edges.size();
  control.onEdge = [&](const sequencer::EdgeRecord& e) {
    if (req.progress) reportProgress("sequence", double(e.index + 1) / double(edgeCount));
  };
  auto run = seq.run(*schedule, control);
  if (!run) {
    cancel = true;
    stopAll();  // wakes collectors blocked in waitFrame
    joinAll();
    return run.error();
  }
  log->info("sequence done: {} frames, lateness median {:.1f} µs, max {:.1f} µs{}", run->frames.size(),
            run->lateness.medianUs, run->lateness.maxUs, run->realtime.schedFifo ? " (SCHED_FIFO)" : "");
  joinAll();
  stopAll();
  for (const auto& c : collectors)
    if (c.error) return *c.error;

  std::vector<TriggerEvent> triggers;
  for (const auto& f : run->frames) triggers.push_back({f.index, f.triggerNs});

  CaptureSet set;
  set.source = req.source;
  set.rig = req.rig;
  set.patterns = req.patterns;
  for (std::size_t i = 0; i < cams.size(); ++i) {
    auto matched = matchFrames(triggers, std::move(collectors[i].frames), req.match, req.rig.cameras[i].name);
    if (!matched) return matched.error();
    CameraFrames cam;
    cam.name = req.rig.cameras[i].name;
    cam.frames.resize(req.patterns.size());
    for (std::size_t k = 0; k < run->frames.size(); ++k) {
      const auto& rec = run->frames[k];
      cv::Mat img = (*matched)[k].image;
      if (rec.kind == sequencer::FrameKind::Texture) {
        cam.texture = img;
      } else {
        if (img.channels() == 3) cv::cvtColor(img, img, cv::COLOR_RGB2GRAY);  // luminance of a colour sensor
        cam.frames.at(static_cast<std::size_t>(rec.pattern)) = img;
      }
    }
    set.cameras.push_back(std::move(cam));
  }
  set.metadata["board"] = req.board.name;
  set.metadata["sequence"] = sequencer::reportJson(*run, true);
  set.metadata["timing"] = nlohmann::json::parse(sequencer::toJson(timing));
  return set;
}

}  // namespace facebooth::capture
