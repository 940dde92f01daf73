// A tiny reader for the shared test scans (binary PLY with s,t; OBJ with v/vt/f and an MTL
// map_Kd texture), so the simulator's tests do not depend on facebooth::io.
#pragma once

#include "facebooth/core/mesh.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace facebooth::test {

// fran's DERIVED_fran_head_360.ply: x y z s t floats, faces uchar count + int indices; metres.
inline Mesh readFranPly(const std::filesystem::path& file, const std::filesystem::path& texture) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + file.string());
  std::string line;
  long nv = 0, nf = 0;
  while (std::getline(in, line) && line != "end_header") {
    std::istringstream ls(line);
    std::string a, b;
    long n = 0;
    ls >> a >> b >> n;
    if (a == "element" && b == "vertex") nv = n;
    if (a == "element" && b == "face") nf = n;
  }
  Mesh m;
  m.V.resize(nv, 3);
  m.TC.resize(nv, 2);
  for (long i = 0; i < nv; ++i) {
    float f[5];
    in.read(reinterpret_cast<char*>(f), sizeof f);
    m.V.row(i) << f[0] * 1000.0, f[1] * 1000.0, f[2] * 1000.0;  // metres -> mm
    m.TC.row(i) << f[3], f[4];
  }
  m.F.resize(nf, 3);
  for (long i = 0; i < nf; ++i) {
    unsigned char c = 0;
    in.read(reinterpret_cast<char*>(&c), 1);
    int idx[3];
    if (c != 3) throw std::runtime_error("non-triangle face in " + file.string());
    in.read(reinterpret_cast<char*>(idx), sizeof idx);
    m.F.row(i) << idx[0], idx[1], idx[2];
  }
  if (!in) throw std::runtime_error("truncated " + file.string());
  m.FTC = m.F;
  cv::Mat bgr = cv::imread(texture.string(), cv::IMREAD_COLOR);
  if (bgr.empty()) throw std::runtime_error("cannot read " + texture.string());
  cv::cvtColor(bgr, m.texture, cv::COLOR_BGR2RGB);
  m.textureName = texture.filename().string();
  return m;
}

// OBJ: v, vt, f (polygons fan-triangulated), the first map_Kd of the mtllib as texture.
// scaleToMm multiplies the positions.
inline Mesh readObj(const std::filesystem::path& file, double scaleToMm) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot open " + file.string());
  std::vector<double> v, vt;
  std::vector<int> f, ft;
  std::string line, mtl;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "v") {
      double x, y, z;
      ls >> x >> y >> z;
      v.insert(v.end(), {x * scaleToMm, y * scaleToMm, z * scaleToMm});
    } else if (tag == "vt") {
      double a, b;
      ls >> a >> b;
      vt.insert(vt.end(), {a, b});
    } else if (tag == "mtllib") {
      ls >> mtl;
    } else if (tag == "f") {
      std::vector<int> pv, pt;
      std::string corner;
      while (ls >> corner) {
        int a = 0, b = 0;
        std::sscanf(corner.c_str(), "%d/%d", &a, &b);
        pv.push_back(a < 0 ? static_cast<int>(v.size() / 3) + a : a - 1);
        pt.push_back(b == 0 ? -1 : (b < 0 ? static_cast<int>(vt.size() / 2) + b : b - 1));
      }
      for (std::size_t k = 1; k + 1 < pv.size(); ++k) {
        f.insert(f.end(), {pv[0], pv[k], pv[k + 1]});
        ft.insert(ft.end(), {pt[0], pt[k], pt[k + 1]});
      }
    }
  }
  Mesh m;
  m.V = Eigen::Map<MatX3d>(v.data(), static_cast<Eigen::Index>(v.size() / 3), 3);
  m.F = Eigen::Map<MatX3i>(f.data(), static_cast<Eigen::Index>(f.size() / 3), 3);
  bool uvOk = !vt.empty() && std::find(ft.begin(), ft.end(), -1) == ft.end();
  if (uvOk) {
    m.TC = Eigen::Map<MatX2d>(vt.data(), static_cast<Eigen::Index>(vt.size() / 2), 2);
    m.FTC = Eigen::Map<MatX3i>(ft.data(), static_cast<Eigen::Index>(ft.size() / 3), 3);
  }
  if (uvOk && !mtl.empty()) {
    std::ifstream min(file.parent_path() / mtl);
    while (std::getline(min, line)) {
      std::istringstream ls(line);
      std::string tag, name;
      ls >> tag >> name;
      if (tag == "map_Kd") {
        cv::Mat bgr = cv::imread((file.parent_path() / name).string(), cv::IMREAD_COLOR);
        if (!bgr.empty()) cv::cvtColor(bgr, m.texture, cv::COLOR_BGR2RGB);
        m.textureName = name;
        break;
      }
    }
  }
  return m;
}

}  // namespace facebooth::test
