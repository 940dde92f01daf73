#include "facebooth/sequencer/report_json.hpp"

namespace facebooth::sequencer {
namespace {

const char* kindName(FrameKind k) { return k == FrameKind::Texture ? "texture" : "pattern"; }

}  // namespace

nlohmann::json reportJson(const ScanReport& r, bool withEdges) {
  nlohmann::json frames = nlohmann::json::array();
  for (const FrameRecord& f : r.frames) {
    frames.push_back({{"index", f.index},
                      {"kind", kindName(f.kind)},
                      {"pattern", f.pattern},
                      {"trigger_ns", f.triggerNs},
                      {"exposure_end_ns", f.exposureEndNs},
                      {"stable_begin_ns", f.stableBeginNs},
                      {"stable_end_ns", f.stableEndNs}});
  }
  nlohmann::json j = {
      {"board", r.board},
      {"backend", r.backend},
      {"completed", r.completed},
      {"failure", r.failure},
      {"start_ns", r.startNs},
      {"duration_us", (r.endNs - r.startNs) / 1000},
      {"realtime",
       {{"sched_fifo", r.realtime.schedFifo},
        {"memory_locked", r.realtime.memoryLocked},
        {"detail", r.realtime.detail}}},
      {"lateness_us",
       {{"count", r.lateness.count},
        {"mean", r.lateness.meanUs},
        {"median", r.lateness.medianUs},
        {"p99", r.lateness.p99Us},
        {"max", r.lateness.maxUs}}},
      {"frames", frames},
  };
  if (withEdges) {
    nlohmann::json edges = nlohmann::json::array();
    for (const EdgeRecord& e : r.edges) {
      edges.push_back({{"index", e.index},
                       {"role", board::roleName(e.role)},
                       {"kind", edgeKindName(e.kind)},
                       {"value", e.value},
                       {"frame", e.frame},
                       {"nominal_ns", e.nominalNs},
                       {"deadline_ns", e.deadlineNs},
                       {"measured_ns", e.measuredNs},
                       {"lateness_ns", e.latenessNs}});
    }
    j["edges"] = edges;
  }
  return j;
}

std::string formatReport(const ScanReport& report, bool withEdges) {
  return reportJson(report, withEdges).dump(2);
}

nlohmann::json scheduleJson(const Schedule& s) {
  nlohmann::json edges = nlohmann::json::array();
  for (std::size_t i = 0; i < s.edges.size(); ++i) {
    const ScheduledEdge& e = s.edges[i];
    edges.push_back({{"index", i},
                     {"role", board::roleName(e.role)},
                     {"kind", edgeKindName(e.kind)},
                     {"value", e.value},
                     {"frame", e.frame},
                     {"nominal_us", e.nominalUs}});
  }
  nlohmann::json frames = nlohmann::json::array();
  for (const FrameSchedule& f : s.frames) {
    frames.push_back({{"index", f.index},
                      {"kind", kindName(f.kind)},
                      {"pattern", f.pattern},
                      {"trigger_edge", f.triggerEdge},
                      {"exposure_us", {f.exposure.beginUs, f.exposure.endUs}},
                      {"stable_us", {f.stable.beginUs, f.stable.endUs}}});
  }
  return {{"duration_us", s.durationUs}, {"edges", edges}, {"frames", frames}};
}

}  // namespace facebooth::sequencer
