#include "facebooth/board/board_config.hpp"

#include "facebooth/board/json_reader.hpp"

#include <limits>
#include <map>
#include <utility>

namespace facebooth::board {
namespace {

constexpr std::int64_t kMaxOffset = 4095;

gpio::LineSpec readLine(const JsonReader& r, const std::string& defaultLabel) {
  r.allowOnly({"chip", "offset", "active_low", "label", "camera"});
  gpio::LineSpec line;
  line.chip = r.string("chip");
  if (line.chip.empty()) r.fail("chip", "must not be empty");
  line.offset = static_cast<unsigned>(r.integer("offset", 0, kMaxOffset));
  line.activeLow = r.boolean("active_low", false);
  line.consumer = r.string("label", defaultLabel);
  if (line.consumer.empty()) r.fail("label", "must not be empty");
  return line;
}

nlohmann::json lineJson(const gpio::LineSpec& line) {
  return {{"chip", line.chip}, {"offset", line.offset}, {"active_low", line.activeLow},
          {"label", line.consumer}};
}

}  // namespace

std::string_view roleName(Role role) {
  switch (role) {
    case Role::ProjectorEnable: return "projector_enable";
    case Role::ProjectorAdvance: return "projector_advance";
    case Role::CameraTrigger: return "camera_trigger";
    case Role::IlluminationLed: return "illumination_led";
  }
  return "unknown";
}

std::vector<gpio::LineSpec> BoardConfig::allLines() const {
  std::vector<gpio::LineSpec> all{projectorEnable, projectorAdvance};
  all.insert(all.end(), cameraTriggers.begin(), cameraTriggers.end());
  all.push_back(illuminationLed);
  return all;
}

Status validate(const BoardConfig& board) {
  if (board.cameraTriggers.empty()) {
    return makeError(Errc::InvalidArgument, "board '" + board.name + "' has no camera_trigger line");
  }
  std::vector<std::pair<std::string, gpio::LineSpec>> roles{
      {"projector_enable", board.projectorEnable}, {"projector_advance", board.projectorAdvance}};
  for (std::size_t i = 0; i < board.cameraTriggers.size(); ++i) {
    roles.emplace_back("camera_trigger[" + std::to_string(i) + "]", board.cameraTriggers[i]);
  }
  roles.emplace_back("illumination_led", board.illuminationLed);
  std::map<std::pair<std::string, unsigned>, std::string> used;
  for (const auto& [role, line] : roles) {
    if (line.chip.empty()) {
      return makeError(Errc::InvalidArgument, "board '" + board.name + "': " + role + " has no chip");
    }
    auto [it, fresh] = used.emplace(std::make_pair(line.chip, line.offset), role);
    if (!fresh) {
      return makeError(Errc::InvalidArgument, "board '" + board.name + "': " + role + " uses " +
                                                  gpio::describe(line) + ", already used by " +
                                                  it->second);
    }
  }
  for (const gpio::LineSpec& t : board.cameraTriggers) {
    if (t.chip != board.cameraTriggers.front().chip) {
      return makeError(Errc::InvalidArgument,
                       "board '" + board.name + "': camera trigger " + gpio::describe(t) +
                           " is not on the chip of " + gpio::describe(board.cameraTriggers.front()) +
                           "; all trigger lines must share one chip so they switch in one write");
    }
  }
  if (board.tolerances.maxLatenessUs <= 0) {
    return makeError(Errc::InvalidArgument, "board '" + board.name +
                                                "': tolerances.max_lateness_us must be > 0");
  }
  return {};
}

Result<BoardConfig> parseBoard(std::string_view json, const std::string& source) {
  BoardConfig board;
  Status s = readJsonConfig(json, source, [&](const JsonReader& root) {
    root.allowOnly({"format", "name", "description", "lines", "tolerances"});
    const std::string format = root.string("format");
    if (format != kBoardFormat) {
      root.fail("format", "expected \"" + std::string(kBoardFormat) + "\", got \"" + format + "\"");
    }
    board.name = root.string("name");
    if (board.name.empty()) root.fail("name", "must not be empty");
    board.description = root.string("description", "");

    const JsonReader lines = root.object("lines");
    lines.allowOnly({"projector_enable", "projector_advance", "camera_trigger", "illumination_led"});
    board.projectorEnable = readLine(lines.object("projector_enable"), "projector_enable");
    board.projectorAdvance = readLine(lines.object("projector_advance"), "projector_advance");
    board.illuminationLed = readLine(lines.object("illumination_led"), "illumination_led");

    const nlohmann::json& trig = lines.raw("camera_trigger");
    if (trig.is_object()) {
      board.cameraTriggers.push_back(readLine(lines.object("camera_trigger"), "camera_trigger"));
    } else if (trig.is_array()) {
      if (trig.empty()) lines.fail("camera_trigger", "empty list; give one line or one per camera");
      for (std::size_t i = 0; i < trig.size(); ++i) {
        const std::string path = lines.keyPath("camera_trigger") + "[" + std::to_string(i) + "]";
        const JsonReader item(trig[i], path);
        const std::string camera = item.string("camera", "cam" + std::to_string(i));
        if (camera.empty()) item.fail("camera", "must not be empty");
        board.cameraTriggers.push_back(readLine(item, "cam_" + camera + "_trigger"));
      }
    } else {
      lines.fail("camera_trigger",
                 "expected an object (one shared line) or an array (one per camera), got " +
                     jsonTypeName(trig));
    }

    if (root.has("tolerances")) {
      const JsonReader tol = root.object("tolerances");
      tol.allowOnly({"max_lateness_us"});
      board.tolerances.maxLatenessUs =
          tol.integer("max_lateness_us", 1, 10'000'000, board.tolerances.maxLatenessUs);
    }
    if (Status v = validate(board); !v) throw ConfigProblem(v.error().message);
  });
  if (!s) return s.error();
  return board;
}

Result<BoardConfig> loadBoard(const std::filesystem::path& file) {
  auto text = readTextFile(file);
  if (!text) return text.error();
  return parseBoard(*text, file.string());
}

std::string toJson(const BoardConfig& board) {
  nlohmann::json triggers = nlohmann::json::array();
  for (const gpio::LineSpec& t : board.cameraTriggers) triggers.push_back(lineJson(t));
  nlohmann::json j = {
      {"format", kBoardFormat},
      {"name", board.name},
      {"description", board.description},
      {"lines",
       {{"projector_enable", lineJson(board.projectorEnable)},
        {"projector_advance", lineJson(board.projectorAdvance)},
        {"camera_trigger", triggers},
        {"illumination_led", lineJson(board.illuminationLed)}}},
      {"tolerances", {{"max_lateness_us", board.tolerances.maxLatenessUs}}},
  };
  return j.dump(2) + "\n";
}

}  // namespace facebooth::board
