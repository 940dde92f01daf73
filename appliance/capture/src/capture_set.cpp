#include "facebooth/capture/capture_set.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/io/atomic_file.hpp"
#include "facebooth/io/image_io.hpp"

#include <opencv2/imgcodecs.hpp>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

namespace facebooth::capture {
namespace fs = std::filesystem;
namespace {

const std::map<sl::PatternKind, std::string> kKindNames = {
    {sl::PatternKind::White, "white"}, {sl::PatternKind::Black, "black"},
    {sl::PatternKind::Gray, "gray"},   {sl::PatternKind::GrayInverse, "gray_inverse"},
    {sl::PatternKind::Phase, "phase"}, {sl::PatternKind::Image, "image"}};
const std::map<sl::PatternAxis, std::string> kAxisNames = {
    {sl::PatternAxis::None, "none"}, {sl::PatternAxis::Columns, "columns"}, {sl::PatternAxis::Rows, "rows"}};

template <class E>
E enumFromName(const std::map<E, std::string>& names, const std::string& name, const fs::path& file,
               const std::string& key) {
  for (const auto& [value, n] : names)
    if (n == name) return value;
  throw FileError(file, key + ": unknown value '" + name + "'");
}

std::string frameFile(std::size_t index, const std::string& name) {
  return (index < 10 ? "0" : "") + std::to_string(index) + "_" + name + ".png";
}

// Raw image reading that keeps the pixel type (io::readImage always gives RGB8).
cv::Mat readFrame(const fs::path& file, int flags) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw FileError(file, "missing (named in manifest.json)");
  cv::Mat img = cv::imread(file.string(), flags);
  if (img.empty()) throw FileError(file, "not a readable PNG image");
  return img;
}

}  // namespace

void validate(const CaptureSet& set) {
  calib::validate(set.rig);
  if (set.patterns.size() == 0) throw InvalidInputError("capture set has no patterns");
  if (set.patterns.info.size() != set.patterns.images.size())
    throw InvalidInputError("pattern set has " + std::to_string(set.patterns.info.size()) + " descriptions for " +
                            std::to_string(set.patterns.images.size()) + " images");
  if (set.cameras.size() != set.rig.cameras.size())
    throw InvalidInputError("capture set has " + std::to_string(set.cameras.size()) + " cameras, the rig " +
                            std::to_string(set.rig.cameras.size()));
  for (std::size_t c = 0; c < set.cameras.size(); ++c) {
    const auto& cam = set.cameras[c];
    const auto& dev = set.rig.cameras[c];
    if (cam.name != dev.name)
      throw InvalidInputError("camera " + std::to_string(c) + " is named '" + cam.name + "', the rig says '" +
                              dev.name + "'");
    if (cam.frames.size() != set.patterns.size())
      throw InvalidInputError("camera " + cam.name + " has " + std::to_string(cam.frames.size()) + " frames for " +
                              std::to_string(set.patterns.size()) + " patterns");
    for (std::size_t f = 0; f < cam.frames.size(); ++f) {
      const cv::Mat& m = cam.frames[f];
      if (m.cols != dev.width || m.rows != dev.height || (m.type() != CV_8UC1 && m.type() != CV_16UC1))
        throw InvalidInputError("camera " + cam.name + " frame " + std::to_string(f) + " (" +
                                set.patterns.info[f].name + ") is not a " + std::to_string(dev.width) + "x" +
                                std::to_string(dev.height) + " mono image");
    }
    if (!cam.texture.empty() && (cam.texture.cols != dev.width || cam.texture.rows != dev.height))
      throw InvalidInputError("camera " + cam.name + " texture frame has the wrong size");
  }
}

void writeCaptureSet(const CaptureSet& set, const fs::path& dir, bool overwrite,
                     const std::function<void(const fs::path& staging)>& extra) {
  validate(set);
  io::writeFolderAtomically(dir, overwrite, "capture set", [&](const fs::path& staging) {
    fs::create_directories(staging / "patterns");
    nlohmann::json frames = nlohmann::json::array();
    for (std::size_t i = 0; i < set.patterns.size(); ++i) {
      const auto& info = set.patterns.info[i];
      const std::string file = "patterns/" + frameFile(i, info.name);
      io::writeImage(staging / file, set.patterns.images[i]);
      frames.push_back({{"index", i},
                        {"name", info.name},
                        {"kind", kKindNames.at(info.kind)},
                        {"axis", kAxisNames.at(info.axis)},
                        {"bit", info.bit},
                        {"step", info.step},
                        {"file", file}});
    }
    nlohmann::json cams = nlohmann::json::array();
    for (const auto& cam : set.cameras) {
      const fs::path camDir = fs::path("cameras") / cam.name;
      fs::create_directories(staging / camDir);
      nlohmann::json files = nlohmann::json::array();
      for (std::size_t i = 0; i < cam.frames.size(); ++i) {
        const std::string file = (camDir / frameFile(i, set.patterns.info[i].name)).string();
        io::writeImage(staging / file, cam.frames[i]);
        files.push_back(file);
      }
      nlohmann::json c = {
          {"name", cam.name}, {"frames", files}, {"bit_depth", cam.frames.front().type() == CV_16UC1 ? 10 : 8}};
      if (!cam.texture.empty()) {
        const std::string file = (camDir / "texture.png").string();
        io::writeImage(staging / file, cam.texture);
        c["texture"] = file;
      }
      cams.push_back(c);
    }
    calib::writeRig(set.rig, staging / "rig.json");
    const auto& p = set.patterns.params;
    nlohmann::json manifest = {{"format", "facebooth-capture"},
                               {"version", 1},
                               {"source", set.source},
                               {"rig", "rig.json"},
                               {"patterns",
                                {{"set", set.patterns.name},
                                 {"width", p.width},
                                 {"height", p.height},
                                 {"period_px", p.periodPx},
                                 {"phase_steps", p.phaseSteps},
                                 {"rows", p.rows},
                                 {"frames", frames}}},
                               {"cameras", cams},
                               {"metadata", set.metadata}};
    if (extra) extra(staging);
    io::writeFileAtomically(staging / "manifest.json", manifest.dump(2) + "\n");
  });
}

CaptureSet readCaptureSet(const fs::path& dir) {
  const fs::path manifestFile = dir / "manifest.json";
  std::ifstream in(manifestFile);
  if (!in) throw FileError(manifestFile, "missing or unreadable: is this a capture folder?");
  nlohmann::json m;
  try {
    m = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw FileError(manifestFile, std::string("malformed JSON: ") + e.what());
  }
  CaptureSet set;
  try {
    if (m.at("format").get<std::string>() != "facebooth-capture")
      throw FileError(manifestFile, "format is not facebooth-capture");
    if (m.at("version").get<int>() != 1)
      throw FileError(manifestFile, "version " + m.at("version").dump() + " is not supported (1 is)");
    set.source = m.at("source").get<std::string>();
    set.rig = calib::readRig(dir / m.at("rig").get<std::string>());
    const auto& pj = m.at("patterns");
    set.patterns.name = pj.at("set").get<std::string>();
    set.patterns.params.width = pj.at("width").get<int>();
    set.patterns.params.height = pj.at("height").get<int>();
    set.patterns.params.periodPx = pj.at("period_px").get<int>();
    set.patterns.params.phaseSteps = pj.at("phase_steps").get<int>();
    set.patterns.params.rows = pj.at("rows").get<bool>();
    for (const auto& f : pj.at("frames")) {
      sl::PatternInfo info;
      info.name = f.at("name").get<std::string>();
      info.kind = enumFromName(kKindNames, f.at("kind").get<std::string>(), manifestFile, "patterns.frames.kind");
      info.axis = enumFromName(kAxisNames, f.at("axis").get<std::string>(), manifestFile, "patterns.frames.axis");
      info.bit = f.at("bit").get<int>();
      info.step = f.at("step").get<int>();
      set.patterns.info.push_back(info);
    }
    // The images are listed first and decoded afterwards on every core (PNG decoding is most of the reading time).
    struct ImageJob {
      fs::path file;
      int flags;     // cv::imread flags of a frame
      bool texture;  // the RGB texture frame (io::readImage), not a frame
      cv::Mat* out;
    };
    std::vector<ImageJob> jobs;
    set.patterns.images.resize(set.patterns.info.size());
    for (std::size_t i = 0; i < set.patterns.info.size(); ++i)
      jobs.push_back({dir / pj.at("frames").at(i).at("file").get<std::string>(), cv::IMREAD_GRAYSCALE, false,
                      &set.patterns.images[i]});
    set.cameras.resize(m.at("cameras").size());
    for (std::size_t k = 0; k < set.cameras.size(); ++k) {
      const auto& c = m.at("cameras").at(k);
      CameraFrames& cam = set.cameras[k];
      cam.name = c.at("name").get<std::string>();
      cam.frames.resize(c.at("frames").size());
      for (std::size_t i = 0; i < cam.frames.size(); ++i)
        jobs.push_back({dir / c.at("frames").at(i).get<std::string>(), cv::IMREAD_UNCHANGED, false, &cam.frames[i]});
      if (c.contains("texture")) jobs.push_back({dir / c.at("texture").get<std::string>(), 0, true, &cam.texture});
    }
    set.metadata = m.value("metadata", nlohmann::json::object());
    std::atomic<std::size_t> next{0};
    std::mutex failMutex;
    std::exception_ptr failure;
    auto work = [&] {
      for (std::size_t j = next++; j < jobs.size(); j = next++) {
        try {
          *jobs[j].out = jobs[j].texture ? io::readImage(jobs[j].file) : readFrame(jobs[j].file, jobs[j].flags);
        } catch (...) {
          std::lock_guard lock(failMutex);
          if (!failure) failure = std::current_exception();
        }
      }
    };
    std::vector<std::thread> threads;
    const unsigned helpers = std::max(1u, std::thread::hardware_concurrency()) - 1;
    for (unsigned t = 0; t < helpers; ++t) threads.emplace_back(work);
    work();
    for (auto& t : threads) t.join();
    if (failure) std::rethrow_exception(failure);
  } catch (const nlohmann::json::exception& e) {
    throw FileError(manifestFile, std::string("missing or wrong key: ") + e.what());
  }
  try {
    validate(set);
  } catch (const InvalidInputError& e) {
    throw FileError(dir, e.what());
  }
  return set;
}

}  // namespace facebooth::capture
