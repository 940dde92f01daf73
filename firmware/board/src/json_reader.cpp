#include "facebooth/board/json_reader.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace facebooth::board {

std::string jsonTypeName(const nlohmann::json& value) {
  switch (value.type()) {
    case nlohmann::json::value_t::null: return "null";
    case nlohmann::json::value_t::object: return "an object";
    case nlohmann::json::value_t::array: return "an array";
    case nlohmann::json::value_t::string: return "the string " + value.dump();
    case nlohmann::json::value_t::boolean: return "a boolean";
    case nlohmann::json::value_t::number_float: return "the number " + value.dump();
    case nlohmann::json::value_t::number_integer:
    case nlohmann::json::value_t::number_unsigned: return "the integer " + value.dump();
    default: return "an unsupported value";
  }
}

JsonReader::JsonReader(const nlohmann::json& object, std::string path)
    : object_(object), path_(std::move(path)) {
  if (!object_.is_object()) {
    throw ConfigProblem((path_.empty() ? std::string("top level") : path_) +
                        ": expected an object, got " + jsonTypeName(object_));
  }
}

std::string JsonReader::keyPath(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

void JsonReader::fail(std::string_view key, const std::string& problem) const {
  throw ConfigProblem(keyPath(key) + ": " + problem);
}

bool JsonReader::has(std::string_view key) const { return object_.contains(key); }

void JsonReader::allowOnly(std::initializer_list<std::string_view> allowed) const {
  for (const auto& [key, value] : object_.items()) {
    bool known = false;
    for (std::string_view a : allowed) known = known || key == a;
    if (!known) {
      std::string list;
      for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      fail(key, "unknown key (allowed here: " + list + ")");
    }
  }
}

const nlohmann::json& JsonReader::raw(std::string_view key) const {
  auto it = object_.find(key);
  if (it == object_.end()) fail(key, "missing");
  return *it;
}

std::string JsonReader::string(std::string_view key) const {
  const nlohmann::json& v = raw(key);
  if (!v.is_string()) fail(key, "expected a string, got " + jsonTypeName(v));
  return v.get<std::string>();
}

std::string JsonReader::string(std::string_view key, const std::string& fallback) const {
  return has(key) ? string(key) : fallback;
}

bool JsonReader::boolean(std::string_view key, bool fallback) const {
  if (!has(key)) return fallback;
  const nlohmann::json& v = raw(key);
  if (!v.is_boolean()) fail(key, "expected true or false, got " + jsonTypeName(v));
  return v.get<bool>();
}

std::int64_t JsonReader::integer(std::string_view key, std::int64_t min, std::int64_t max) const {
  const nlohmann::json& v = raw(key);
  const std::string range = "an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  if (!v.is_number_integer()) fail(key, "expected " + range + ", got " + jsonTypeName(v));
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(max)) {
    fail(key, "expected " + range + ", got " + v.dump());
  }
  const std::int64_t x = v.get<std::int64_t>();
  if (x < min || x > max) fail(key, "expected " + range + ", got " + v.dump());
  return x;
}

std::int64_t JsonReader::integer(std::string_view key, std::int64_t min, std::int64_t max,
                                 std::int64_t fallback) const {
  return has(key) ? integer(key, min, max) : fallback;
}

JsonReader JsonReader::object(std::string_view key) const {
  const nlohmann::json& v = raw(key);
  if (!v.is_object()) fail(key, "expected an object, got " + jsonTypeName(v));
  return JsonReader(v, keyPath(key));
}

Status readJsonConfig(std::string_view text, const std::string& source,
                      const std::function<void(const JsonReader&)>& read) {
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    return makeError(Errc::Corrupt, source + ": not valid JSON (" + e.what() + ")");
  }
  try {
    read(JsonReader(root, ""));
  } catch (const ConfigProblem& e) {
    return makeError(Errc::InvalidArgument, source + ": " + e.what());
  } catch (const nlohmann::json::exception& e) {
    return makeError(Errc::InvalidArgument, source + ": " + e.what());
  }
  return {};
}

Result<std::string> readTextFile(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    const int err = errno;
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) {
      return makeError(Errc::NotFound, file.string() + ": no such file");
    }
    return makeError(Errc::Io, file.string() + ": cannot open: " + std::strerror(err));
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return makeError(Errc::Io, file.string() + ": read failed");
  return ss.str();
}

Status writeTextFile(const std::filesystem::path& file, std::string_view text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) {
    const int err = errno;
    return makeError(Errc::Io, file.string() + ": cannot open for writing: " + std::strerror(err));
  }
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) return makeError(Errc::Io, file.string() + ": write failed");
  return {};
}

}  // namespace facebooth::board
