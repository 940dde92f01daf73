// Booth technician commands: `facebooth cameras`, `facebooth schedule`, `facebooth lights-off`.
#include "commands.hpp"

#include "facebooth/board/board_config.hpp"
#include "facebooth/capture/libcamera/provider.hpp"
#include "facebooth/core/error.hpp"
#include "facebooth/gpio/gpiod_backend.hpp"
#include "facebooth/sequencer/report_json.hpp"
#include "facebooth/sequencer/schedule.hpp"
#include "facebooth/sequencer/sequencer.hpp"

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>

namespace facebooth::cli {
namespace {

// Hardware errors arrive as Result: at the CLI boundary they become the same exception the geometry layers throw.
template <class T>
T orThrow(Result<T> r) {
  if (!r.ok()) throw InvalidInputError(r.error().what());
  return std::move(r).value();
}

int listCameras(bool json) {
  ::setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", 0);  // libcamera's own chatter only when asked for (env var set)
  auto provider = orThrow(capture::LibcameraProvider::create());
  const auto cams = orThrow(provider->list());
  if (json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& c : cams) out.push_back({{"id", c.id}, {"model", c.model}, {"location", c.location}});
    std::cout << out.dump(2) << "\n";
  } else {
    for (const auto& c : cams)
      std::cout << c.id << "  " << c.model << (c.location.empty() ? "" : "  " + c.location) << "\n";
  }
  if (cams.empty()) throw InvalidInputError("no cameras found (are they connected and is the camera stack loaded?)");
  return 0;
}

int printSchedule(const std::filesystem::path& timingFile, int patterns, bool json) {
  sequencer::ScanTiming timing;
  if (!timingFile.empty()) timing = orThrow(sequencer::loadScanTiming(timingFile));
  if (patterns > 0) timing.patternCount = patterns;
  const auto plan = orThrow(sequencer::schedule(timing));
  if (json) {
    std::cout << sequencer::scheduleJson(plan).dump(2) << "\n";
    return 0;
  }
  std::cout << plan.frames.size() << " frames, " << plan.edges.size() << " edges, " << plan.durationUs / 1000.0
            << " ms (period " << sequencer::patternPeriodUs(timing) / 1000.0 << " ms per pattern)\n";
  for (const auto& f : plan.frames)
    std::cout << "  frame " << f.index << "  "
              << (f.kind == sequencer::FrameKind::Texture ? "texture" : "pattern " + std::to_string(f.pattern))
              << "  exposure " << f.exposure.beginUs << "–" << f.exposure.endUs << " µs, stable " << f.stable.beginUs
              << "–" << f.stable.endUs << " µs\n";
  return 0;
}

int lightsOff(const std::filesystem::path& boardFile) {
  const auto board = orThrow(board::loadBoard(boardFile));
  gpio::GpiodBackend gpio;
  if (Status s = sequencer::driveSafeState(gpio, board); !s.ok()) throw InvalidInputError(s.error().what());
  std::cout << "board '" << board.name << "': projector off, triggers low, LED off\n";
  return 0;
}

}  // namespace

void addHardwareCommands(CLI::App& app, Command* run) {
  auto camerasJson = std::make_shared<bool>(false);
  CLI::App* cams = app.add_subcommand("cameras", "List the cameras libcamera sees (id, sensor model, location)");
  cams->add_flag("--json", *camerasJson, "Print the list as JSON");
  cams->callback([run, camerasJson] { *run = [camerasJson] { return listCameras(*camerasJson); }; });

  auto timing = std::make_shared<std::filesystem::path>();
  auto patterns = std::make_shared<int>(0);
  auto scheduleJson = std::make_shared<bool>(false);
  CLI::App* sched = app.add_subcommand("schedule", "Print the timing of one scan: every frame's exposure and stable window");
  sched->add_option("--timing", *timing, "Scan timing file (JSON); default timing if absent")->check(CLI::ExistingFile);
  sched->add_option("--patterns", *patterns, "Number of patterns (overrides the file)")->check(CLI::PositiveNumber);
  sched->add_flag("--json", *scheduleJson, "Print every edge and frame as JSON");
  sched->callback([run, timing, patterns, scheduleJson] {
    *run = [timing, patterns, scheduleJson] { return printSchedule(*timing, *patterns, *scheduleJson); };
  });

  auto board = std::make_shared<std::filesystem::path>();
  CLI::App* off = app.add_subcommand("lights-off", "Drive the board's safe state: projector off, triggers low, LED off");
  off->add_option("--board", *board, "Board file (firmware/board/boards/*.json)")->required()->check(CLI::ExistingFile);
  off->callback([run, board] { *run = [board] { return lightsOff(*board); }; });
}

}  // namespace facebooth::cli
