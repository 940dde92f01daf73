#include "facebooth/capture/frame_matcher.hpp"

#include <algorithm>
#include <cstdlib>
#include <string>

namespace facebooth::capture {

std::string_view pixelFormatName(PixelFormat format) {
  switch (format) {
    case PixelFormat::Mono8: return "mono8";
    case PixelFormat::Mono16: return "mono16";
    case PixelFormat::Rgb8: return "rgb8";
  }
  return "unknown";
}

Result<std::vector<Frame>> matchFrames(std::span<const TriggerEvent> triggers, std::vector<Frame> frames,
                                       const MatchParams& params, std::string_view cameraName) {
  const std::string cam(cameraName);
  std::vector<TriggerEvent> sorted(triggers.begin(), triggers.end());
  std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.timeNs < b.timeNs; });
  std::sort(frames.begin(), frames.end(), [](const Frame& a, const Frame& b) { return a.timestampNs < b.timestampNs; });

  // Nearest trigger (by expected frame time) for every frame; triggers are time-sorted, so binary search.
  std::vector<int> frameOfTrigger(sorted.size(), -1);
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const std::int64_t t = frames[f].timestampNs - params.latencyNs;
    auto it = std::lower_bound(sorted.begin(), sorted.end(), t,
                               [](const TriggerEvent& e, std::int64_t v) { return e.timeNs < v; });
    std::size_t best = sorted.size();
    std::int64_t bestDev = 0;
    for (auto cand : {it, it == sorted.begin() ? sorted.end() : std::prev(it)}) {
      if (cand == sorted.end()) continue;
      const std::int64_t dev = std::llabs(cand->timeNs - t);
      if (best == sorted.size() || dev < bestDev) {
        best = static_cast<std::size_t>(cand - sorted.begin());
        bestDev = dev;
      }
    }
    if (best == sorted.size() || bestDev > params.toleranceNs)
      return makeError(Errc::HardwareFault,
                       "camera " + cam + ": frame with sequence " + std::to_string(frames[f].sequence) +
                           " matches no trigger (nearest is " + std::to_string(bestDev / 1000) + " µs off, tolerance " +
                           std::to_string(params.toleranceNs / 1000) + " µs)");
    if (frameOfTrigger[best] >= 0)
      return makeError(Errc::HardwareFault, "camera " + cam + ": two frames (sequence " +
                                                std::to_string(frames[frameOfTrigger[best]].sequence) + " and " +
                                                std::to_string(frames[f].sequence) + ") for trigger " +
                                                std::to_string(sorted[best].index));
    frameOfTrigger[best] = static_cast<int>(f);
  }

  std::vector<Frame> out(sorted.size());
  std::vector<std::size_t> order(sorted.size());
  for (std::size_t k = 0; k < sorted.size(); ++k) {
    if (frameOfTrigger[k] < 0)
      return makeError(Errc::Timeout, "camera " + cam + ": no frame for trigger " + std::to_string(sorted[k].index) +
                                          " (frame lost or trigger not seen by the sensor)");
    if (k > 0) {
      const auto prev = frames[frameOfTrigger[k - 1]].sequence;
      const auto cur = frames[frameOfTrigger[k]].sequence;
      if (cur != prev + 1)
        return makeError(Errc::HardwareFault, "camera " + cam + ": sequence jumps from " + std::to_string(prev) +
                                                  " to " + std::to_string(cur) + " at trigger " +
                                                  std::to_string(sorted[k].index) + " (a frame was dropped)");
    }
  }
  // Return in trigger-index order (the order of the schedule), not time order.
  std::vector<std::pair<int, std::size_t>> byIndex;
  for (std::size_t k = 0; k < sorted.size(); ++k) byIndex.emplace_back(sorted[k].index, k);
  std::sort(byIndex.begin(), byIndex.end());
  out.clear();
  for (const auto& [index, k] : byIndex) out.push_back(std::move(frames[frameOfTrigger[k]]));
  return out;
}

}  // namespace facebooth::capture
