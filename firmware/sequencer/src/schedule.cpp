#include "facebooth/sequencer/schedule.hpp"

#include <algorithm>
#include <numeric>

namespace facebooth::sequencer {
namespace {

struct KindInfo {
  Role role;
  int value;
};

KindInfo info(EdgeKind kind) {
  switch (kind) {
    case EdgeKind::ProjectorOn: return {Role::ProjectorEnable, 1};
    case EdgeKind::ProjectorOff: return {Role::ProjectorEnable, 0};
    case EdgeKind::AdvanceRise: return {Role::ProjectorAdvance, 1};
    case EdgeKind::AdvanceFall: return {Role::ProjectorAdvance, 0};
    case EdgeKind::TriggerRise: return {Role::CameraTrigger, 1};
    case EdgeKind::TriggerFall: return {Role::CameraTrigger, 0};
    case EdgeKind::LedOn: return {Role::IlluminationLed, 1};
    case EdgeKind::LedOff: return {Role::IlluminationLed, 0};
  }
  return {Role::ProjectorEnable, 0};
}

class Builder {
 public:
  std::size_t add(EdgeKind kind, int frame, std::vector<After> after) {
    ScheduledEdge e;
    e.kind = kind;
    e.role = info(kind).role;
    e.value = info(kind).value;
    e.frame = frame;
    e.nominalUs = earliest(after);
    e.after = std::move(after);
    edges.push_back(std::move(e));
    return edges.size() - 1;
  }
  std::int64_t earliest(const std::vector<After>& after) const {
    std::int64_t t = 0;
    for (const After& a : after) t = std::max(t, edges[a.edge].nominalUs + a.gapUs);
    return t;
  }
  std::vector<ScheduledEdge> edges;
};

}  // namespace

std::string_view edgeKindName(EdgeKind kind) {
  switch (kind) {
    case EdgeKind::ProjectorOn: return "projector on";
    case EdgeKind::ProjectorOff: return "projector off";
    case EdgeKind::AdvanceRise: return "advance rise";
    case EdgeKind::AdvanceFall: return "advance fall";
    case EdgeKind::TriggerRise: return "trigger rise";
    case EdgeKind::TriggerFall: return "trigger fall";
    case EdgeKind::LedOn: return "LED on";
    case EdgeKind::LedOff: return "LED off";
  }
  return "unknown";
}

Result<Schedule> schedule(const ScanTiming& t) {
  if (Status v = validate(t); !v) return v.error();
  Builder b;
  std::vector<FrameSchedule> frames;
  // The camera is ready for the next trigger once the previous exposure and readout are done.
  std::vector<After> cameraReady;
  auto addTriggerPulse = [&](int frame, std::vector<After> after, std::int64_t exposureUs) {
    after.insert(after.end(), cameraReady.begin(), cameraReady.end());
    const std::size_t rise = b.add(EdgeKind::TriggerRise, frame, std::move(after));
    b.add(EdgeKind::TriggerFall, frame, {{rise, t.triggerPulseUs}});
    cameraReady = {{rise, exposureUs + t.readoutUs}};
    return rise;
  };
  int frameIndex = 0;
  const auto& tex = t.texture;

  std::vector<After> projectorOnAfter;
  if (tex.placement == TexturePlacement::Before) {
    const int f = frameIndex++;
    const std::size_t led = b.add(EdgeKind::LedOn, f, {});
    const std::size_t trig = addTriggerPulse(f, {{led, tex.ledSettleUs}}, tex.exposureUs);
    const std::size_t ledOff = b.add(EdgeKind::LedOff, f, {{trig, tex.exposureUs}});
    FrameSchedule fs;
    fs.index = f;
    fs.kind = FrameKind::Texture;
    fs.triggerEdge = trig;
    fs.exposureUs = tex.exposureUs;
    fs.stableBegin = {{led, tex.ledSettleUs}};
    fs.stableEndEdge = ledOff;
    frames.push_back(fs);
    projectorOnAfter = {{ledOff, 0}};  // the projector may warm up during the texture readout
  }

  const std::size_t on = b.add(EdgeKind::ProjectorOn, -1, projectorOnAfter);
  std::vector<After> nextAdvance = {{on, t.warmupUs}};
  std::size_t lastPatternFrame = 0;
  for (int k = 0; k < t.patternCount; ++k) {
    const int f = frameIndex++;
    const std::size_t adv = b.add(EdgeKind::AdvanceRise, f, nextAdvance);
    b.add(EdgeKind::AdvanceFall, f, {{adv, t.advancePulseUs}});
    const std::size_t trig = addTriggerPulse(f, {{adv, t.settleUs}}, t.exposureUs);
    if (k > 0) frames.back().stableEndEdge = adv;
    FrameSchedule fs;
    fs.index = f;
    fs.kind = FrameKind::Pattern;
    fs.pattern = k;
    fs.triggerEdge = trig;
    fs.exposureUs = t.exposureUs;
    fs.stableBegin = {{adv, t.settleUs}};
    frames.push_back(fs);
    lastPatternFrame = frames.size() - 1;
    nextAdvance = {{trig, t.exposureUs + t.readoutUs}};
  }

  if (tex.placement == TexturePlacement::After) {
    const int f = frameIndex++;
    FrameSchedule fs;
    fs.index = f;
    fs.kind = FrameKind::Texture;
    fs.exposureUs = tex.exposureUs;
    const std::size_t led = b.add(EdgeKind::LedOn, f, nextAdvance);
    if (tex.projector == TextureProjector::Off) {
      const std::size_t off = b.add(EdgeKind::ProjectorOff, f, nextAdvance);
      frames[lastPatternFrame].stableEndEdge = off;
      fs.stableBegin = {{led, tex.ledSettleUs}, {off, 0}};
      fs.triggerEdge = addTriggerPulse(f, fs.stableBegin, tex.exposureUs);
      fs.stableEndEdge = b.add(EdgeKind::LedOff, f, {{fs.triggerEdge, tex.exposureUs}});
    } else {
      const std::size_t adv = b.add(EdgeKind::AdvanceRise, f, nextAdvance);
      b.add(EdgeKind::AdvanceFall, f, {{adv, t.advancePulseUs}});
      frames[lastPatternFrame].stableEndEdge = adv;
      fs.stableBegin = {{led, tex.ledSettleUs}, {adv, t.settleUs}};
      fs.triggerEdge = addTriggerPulse(f, fs.stableBegin, tex.exposureUs);
      fs.stableEndEdge = b.add(EdgeKind::LedOff, f, {{fs.triggerEdge, tex.exposureUs}});
      b.add(EdgeKind::ProjectorOff, -1, {{fs.triggerEdge, tex.exposureUs}});
    }
    frames.push_back(fs);
  } else {
    frames[lastPatternFrame].stableEndEdge = b.add(EdgeKind::ProjectorOff, -1, nextAdvance);
  }

  // Sort by nominal time; ties keep insertion (= causal) order, so every constraint still
  // points to an earlier edge.
  std::vector<std::size_t> order(b.edges.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t c) {
    return b.edges[a].nominalUs < b.edges[c].nominalUs;
  });
  std::vector<std::size_t> newIndex(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) newIndex[order[i]] = i;
  auto remap = [&](std::vector<After>& after) {
    for (After& a : after) a.edge = newIndex[a.edge];
  };

  Schedule s;
  s.timing = t;
  s.edges.reserve(order.size());
  for (std::size_t i : order) {
    s.edges.push_back(b.edges[i]);
    remap(s.edges.back().after);
  }
  for (FrameSchedule& fs : frames) {
    fs.triggerEdge = newIndex[fs.triggerEdge];
    fs.stableEndEdge = newIndex[fs.stableEndEdge];
    remap(fs.stableBegin);
    const std::int64_t trig = s.edges[fs.triggerEdge].nominalUs;
    fs.exposure = {trig, trig + fs.exposureUs};
    std::int64_t begin = 0;
    for (const After& a : fs.stableBegin) begin = std::max(begin, s.edges[a.edge].nominalUs + a.gapUs);
    fs.stable = {begin, s.edges[fs.stableEndEdge].nominalUs};
  }
  s.frames = std::move(frames);
  s.durationUs = s.edges.back().nominalUs;
  for (const After& a : cameraReady) s.durationUs = std::max(s.durationUs, s.edges[newIndex[a.edge]].nominalUs + a.gapUs);
  return s;
}

}  // namespace facebooth::sequencer
