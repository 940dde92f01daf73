// rig.json: reading and writing the rig model, with errors that name the file and the key.
#include "facebooth/calibration/rig.hpp"

#include "facebooth/core/error.hpp"

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <fstream>
#include <iomanip>
#include <sstream>

namespace facebooth::calib {
namespace {

using nlohmann::json;

// Everything thrown while parsing carries the JSON path; the caller adds the file name.
struct ParseError {
  std::string path;
  std::string problem;
};

const json& member(const json& obj, const std::string& key, const std::string& path) {
  if (!obj.is_object()) throw ParseError{path, "expected an object"};
  auto it = obj.find(key);
  if (it == obj.end()) throw ParseError{path.empty() ? key : path + "." + key, "missing key"};
  return *it;
}

std::string joinPath(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

double number(const json& v, const std::string& path) {
  if (!v.is_number()) throw ParseError{path, "expected a number, found " + std::string(v.type_name())};
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw ParseError{path, "not a finite number"};
  return x;
}

std::vector<double> numbers(const json& obj, const std::string& key, const std::string& path, std::size_t expected) {
  const std::string p = joinPath(path, key);
  const json& v = member(obj, key, path);
  if (!v.is_array()) throw ParseError{p, "expected an array of " + std::to_string(expected) + " numbers"};
  if (v.size() != expected) {
    throw ParseError{p, "expected " + std::to_string(expected) + " numbers, found " + std::to_string(v.size())};
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); ++i) out.push_back(number(v[i], p + "[" + std::to_string(i) + "]"));
  return out;
}

int positiveInt(const json& obj, const std::string& key, const std::string& path) {
  const json& v = member(obj, key, path);
  if (!v.is_number_integer() || v.get<long long>() <= 0 || v.get<long long>() > 1'000'000)
    throw ParseError{joinPath(path, key), "expected a positive integer"};
  return v.get<int>();
}

Eigen::Matrix3d matrix3(const std::vector<double>& v) {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = v[static_cast<std::size_t>(3 * r + c)];
  return m;
}

DeviceModel parseDevice(const json& obj, const std::string& path) {
  DeviceModel d;
  const json& name = member(obj, "name", path);
  if (!name.is_string() || name.get<std::string>().empty())
    throw ParseError{joinPath(path, "name"), "expected a non-empty string"};
  d.name = name.get<std::string>();
  d.width = positiveInt(obj, "width", path);
  d.height = positiveInt(obj, "height", path);
  d.K = matrix3(numbers(obj, "K", path, 9));
  if (!(d.K(0, 0) > 0.0) || !(d.K(1, 1) > 0.0))
    throw ParseError{joinPath(path, "K"), "fx and fy (K[0], K[4]) must be positive"};
  if (d.K(1, 0) != 0.0 || d.K(2, 0) != 0.0 || d.K(2, 1) != 0.0 || d.K(2, 2) != 1.0)
    throw ParseError{joinPath(path, "K"), "must be [fx s cx, 0 fy cy, 0 0 1]"};
  const std::vector<double> dist = numbers(obj, "dist", path, 5);
  std::copy(dist.begin(), dist.end(), d.dist.begin());
  d.R = matrix3(numbers(obj, "R", path, 9));
  const double orth = (d.R.transpose() * d.R - Eigen::Matrix3d::Identity()).norm();
  if (orth > 1e-6) {
    std::ostringstream msg;
    msg << "not orthonormal (|RᵀR - I| = " << orth << ")";
    throw ParseError{joinPath(path, "R"), msg.str()};
  }
  if (d.R.determinant() < 0.0) throw ParseError{joinPath(path, "R"), "is a reflection (det = -1)"};
  const std::vector<double> t = numbers(obj, "t", path, 3);
  d.t = Eigen::Vector3d(t[0], t[1], t[2]);
  return d;
}

json deviceJson(const DeviceModel& d) {
  json j;
  j["name"] = d.name;
  j["width"] = d.width;
  j["height"] = d.height;
  auto flat = [](const Eigen::Matrix3d& m) {
    std::vector<double> v;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) v.push_back(m(r, c));
    return v;
  };
  j["K"] = flat(d.K);
  j["dist"] = std::vector<double>(d.dist.begin(), d.dist.end());
  j["R"] = flat(d.R);
  j["t"] = std::vector<double>{d.t.x(), d.t.y(), d.t.z()};
  return j;
}

}  // namespace

Rig parseRig(std::string_view jsonText, const std::filesystem::path& sourceName) {
  json root;
  try {
    root = json::parse(jsonText.begin(), jsonText.end());
  } catch (const json::parse_error& e) {
    throw FileError(sourceName, std::string("not valid JSON: ") + e.what());
  }
  Rig rig;
  try {
    const json& units = member(root, "units", "");
    if (!units.is_string() || units.get<std::string>() != "mm") throw ParseError{"units", "expected \"mm\""};
    const json& frame = member(root, "frame", "");
    if (!frame.is_string()) throw ParseError{"frame", "expected a string"};
    rig.projector = parseDevice(member(root, "projector", ""), "projector");
    const json& cams = member(root, "cameras", "");
    if (!cams.is_array()) throw ParseError{"cameras", "expected an array of devices"};
    for (std::size_t i = 0; i < cams.size(); ++i)
      rig.cameras.push_back(parseDevice(cams[i], "cameras[" + std::to_string(i) + "]"));
  } catch (const ParseError& e) {
    throw FileError(sourceName, e.path + ": " + e.problem);
  }
  try {
    validate(rig);
  } catch (const InvalidInputError& e) {
    throw FileError(sourceName, e.what());
  }
  return rig;
}

std::string formatRig(const Rig& rig) {
  json root;
  root["units"] = "mm";
  root["frame"] = std::string(kRigFrameName);
  root["projector"] = deviceJson(rig.projector);
  root["cameras"] = json::array();
  for (const DeviceModel& c : rig.cameras) root["cameras"].push_back(deviceJson(c));
  return root.dump(2) + "\n";
}

Rig readRig(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw FileError(file, "cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw FileError(file, "read error");
  return parseRig(text.str(), file);
}

void writeRig(const Rig& rig, const std::filesystem::path& file) {
  try {
    validate(rig);
  } catch (const InvalidInputError& e) {
    throw FileError(file, std::string("refusing to write an invalid rig: ") + e.what());
  }
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw FileError(file, "cannot open for writing");
  out << formatRig(rig);
  out.flush();
  if (!out) throw FileError(file, "write error");
}

}  // namespace facebooth::calib
