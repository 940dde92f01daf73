// Strict reading of JSON config objects for the firmware files (board, scan timing): every
// key checked for type and range, unknown keys rejected, messages naming the file and the key
// path ("boards/rpi5.json: lines.camera_trigger[1].offset: expected an integer >= 0, got "x"").
#pragma once

#include "facebooth/core/result.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>

namespace facebooth::board {

// What a JsonReader throws internally; parse functions turn it into an Error at their boundary
// (use readJsonConfig below), so it never leaves this layer.
class ConfigProblem : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A view of one JSON object at a key path, with typed, range-checked getters.
class JsonReader {
 public:
  JsonReader(const nlohmann::json& object, std::string path);

  const std::string& path() const { return path_; }
  bool has(std::string_view key) const;
  // Throws ConfigProblem if the object holds a key not in `allowed`.
  void allowOnly(std::initializer_list<std::string_view> allowed) const;

  std::string string(std::string_view key) const;
  std::string string(std::string_view key, const std::string& fallback) const;
  bool boolean(std::string_view key, bool fallback) const;
  std::int64_t integer(std::string_view key, std::int64_t min, std::int64_t max) const;
  std::int64_t integer(std::string_view key, std::int64_t min, std::int64_t max,
                       std::int64_t fallback) const;
  JsonReader object(std::string_view key) const;
  const nlohmann::json& raw(std::string_view key) const;  // throws if missing
  std::string keyPath(std::string_view key) const;

  [[noreturn]] void fail(std::string_view key, const std::string& problem) const;

 private:
  const nlohmann::json& object_;
  std::string path_;
};

// Short type name of a JSON value for messages ("string", "array", ...).
std::string jsonTypeName(const nlohmann::json& value);

// Parses `text` (named `source` in messages) and hands the root object to `read`. JSON syntax
// errors -> Errc::Corrupt; ConfigProblem from `read` -> Errc::InvalidArgument; both prefixed by
// `source`.
Status readJsonConfig(std::string_view text, const std::string& source,
                      const std::function<void(const JsonReader&)>& read);

// Reads a whole file; NotFound / Io errors name the file.
Result<std::string> readTextFile(const std::filesystem::path& file);
// Writes a whole file (replacing it); Io error names the file.
Status writeTextFile(const std::filesystem::path& file, std::string_view text);

}  // namespace facebooth::board
