// Board files: which GPIO line plays which role in the booth, and the timing tolerances.
// Format (JSON, "facebooth-board/1") documented in firmware/README.md; examples in
// firmware/board/boards/ (rpi5.json, mock.json).
#pragma once

#include "facebooth/core/result.hpp"
#include "facebooth/gpio/line.hpp"

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace facebooth::board {

inline constexpr std::string_view kBoardFormat = "facebooth-board/1";

// The four line roles of the booth (JSON keys in "lines").
enum class Role {
  ProjectorEnable,   // "projector_enable": lamp/LED power of the projector; safe = off
  ProjectorAdvance,  // "projector_advance": rising edge = show the next stored pattern; safe = low
  CameraTrigger,     // "camera_trigger": hardware trigger input of the cameras; safe = low
  IlluminationLed,   // "illumination_led": white LED for the texture frame; safe = off
};
std::string_view roleName(Role role);

struct Tolerances {
  // An edge written later than this after its deadline aborts the scan with DeadlineMissed
  // (µs; default 1000 = 1 ms, well under the 2 ms default settle margin of ScanTiming).
  std::int64_t maxLatenessUs = 1000;
};

struct BoardConfig {
  std::string name;         // short board name ("raspberry-pi-5")
  std::string description;  // free text
  gpio::LineSpec projectorEnable;
  gpio::LineSpec projectorAdvance;
  // Either ONE line wired to every camera, or one line per camera; several lines must share a
  // chip so that they switch in one bulk write (one shared edge).
  std::vector<gpio::LineSpec> cameraTriggers;
  gpio::LineSpec illuminationLed;
  Tolerances tolerances;

  // Every line, in the order enable, advance, triggers..., LED.
  std::vector<gpio::LineSpec> allLines() const;
};

// Checks the invariants the parser enforces (non-empty chips, at least one trigger, triggers on
// one chip, no line used twice). InvalidArgument naming the offending line and role.
Status validate(const BoardConfig& board);

// Parses a board file's text; `source` names it in messages (usually the path).
// Errors: Corrupt (not JSON), InvalidArgument (missing key, wrong type, unknown role or key,
// duplicate line, triggers on different chips) — all prefixed by `source` and the key path.
Result<BoardConfig> parseBoard(std::string_view json, const std::string& source);

// Reads and parses a board file. NotFound / Io name the file.
Result<BoardConfig> loadBoard(const std::filesystem::path& file);

// The board as a board-file JSON text (parseBoard(toJson(b)) reproduces b).
std::string toJson(const BoardConfig& board);

}  // namespace facebooth::board
