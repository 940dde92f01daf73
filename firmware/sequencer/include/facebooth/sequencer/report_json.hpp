// JSON views of a scan's schedule and report, for `facebooth` to show and for logs.
#pragma once

#include "facebooth/sequencer/schedule.hpp"
#include "facebooth/sequencer/sequencer.hpp"

#include <nlohmann/json.hpp>

#include <string>

namespace facebooth::sequencer {

// {board, backend, completed, failure, duration_us, realtime{...}, lateness_us{count, mean,
// median, p99, max}, frames[{index, kind, pattern, trigger_ns, exposure_end_ns,
// stable_begin_ns, stable_end_ns}], edges[...] when withEdges}. Times: CLOCK_MONOTONIC ns.
nlohmann::json reportJson(const ScanReport& report, bool withEdges = false);

// reportJson(...).dump(2).
std::string formatReport(const ScanReport& report, bool withEdges = false);

// {duration_us, edges[{index, role, kind, value, frame, nominal_us}], frames[{index, kind,
// pattern, trigger_edge, exposure_us[b,e], stable_us[b,e]}]}.
nlohmann::json scheduleJson(const Schedule& schedule);

}  // namespace facebooth::sequencer
