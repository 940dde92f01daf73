// FaceContext: the scan in the face frame, built once for all parts.
#include "facebooth/regions/regions.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/landmarks/extra_points.hpp"
#include "facebooth/landmarks/points.hpp"

#include <algorithm>
#include <cmath>
#include <queue>
#include <string>

namespace facebooth::regions {

void edgePathDistances(const FaceContext& face, std::vector<double>& dist, const std::vector<char>* within,
                       double maxMm) {
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (std::size_t v = 0; v < dist.size(); ++v)
    if (std::isfinite(dist[v])) queue.emplace(dist[v], static_cast<int>(v));
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[static_cast<std::size_t>(v)]) continue;
    for (const int w : face.neighbours[static_cast<std::size_t>(v)]) {
      if (within && !(*within)[static_cast<std::size_t>(w)]) continue;
      const double nd = d + (face.V.row(w) - face.V.row(v)).norm();
      if (nd < dist[static_cast<std::size_t>(w)] && nd < maxMm) {
        dist[static_cast<std::size_t>(w)] = nd;
        queue.emplace(nd, w);
      }
    }
  }
}

Eigen::Vector3d FaceContext::point(int index) const {
  if (!usable(index)) {
    const auto& info = landmarks::pointInfo(index);
    throw InvalidInputError("landmark " + std::to_string(index) + " (" + std::string(info.name) + ") is not usable");
  }
  return landmarks.faceMm(index);
}

bool FaceContext::usable(int index) const {
  const landmarks::Landmark& p = landmarks[index];
  return p.usable() && p.confidence >= minConfidence && p.rigMm.allFinite();
}

double LipLine::at(double x) const {
  if (x <= nodes.front().x()) return nodes.front().y();
  if (x >= nodes.back().x()) return nodes.back().y();
  std::size_t i = 1;
  while (nodes[i].x() < x) ++i;
  const Eigen::Vector2d &a = nodes[i - 1], &b = nodes[i];
  return b.x() > a.x() ? a.y() + (b.y() - a.y()) * (x - a.x()) / (b.x() - a.x()) : b.y();
}

LipLines lipLines(const FaceContext& face) {
  for (const int i : {48, 54, 51, 57})
    if (!face.usable(i))
      throw InvalidInputError("lip lines: landmark " + std::to_string(i) + " (" +
                              std::string(landmarks::pointInfo(i).name) + ") is not usable");
  if (!face.usable(62) && !face.usable(66))
    throw InvalidInputError("lip lines: neither inner lip centre (62, 66) is usable");
  // Each node is the mean of the usable points of its group; groups with none are left out.
  const auto line = [&](std::initializer_list<std::initializer_list<int>> groups) {
    LipLine l;
    for (const auto& g : groups) {
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      int n = 0;
      for (const int i : g)
        if (face.usable(i)) {
          sum += face.point(i).head<2>();
          ++n;
        }
      if (n > 0) l.nodes.push_back(sum / n);
    }
    std::stable_sort(l.nodes.begin(), l.nodes.end(),
                     [](const Eigen::Vector2d& p, const Eigen::Vector2d& q) { return p.x() < q.x(); });
    return l;
  };
  return {line({{48}, {49}, {50}, {51}, {52}, {53}, {54}}),
          line({{48}, {60}, {61, 67}, {62, 66}, {63, 65}, {64}, {54}}),
          line({{48}, {59}, {58}, {57}, {56}, {55}, {54}})};
}

FaceContext makeFaceContext(const Mesh& mesh, const landmarks::LandmarkSet& set, const Preset& preset) {
  if (!set.hasFrame) throw InvalidInputError("regions: the landmark set has no face frame (fit one first)");
  if (mesh.V.rows() == 0 || mesh.F.rows() == 0) throw InvalidInputError("regions: the mesh has no triangles");
  validate(mesh);
  FaceContext c;
  c.mesh = &mesh;
  c.landmarks = set;
  c.minConfidence = preset.get("general.min_confidence");
  for (int i = landmarks::pt::kExocanthionRight; i <= 47; ++i)
    if (!c.usable(i))
      throw InvalidInputError("regions: eye landmark " + std::to_string(i) + " (" +
                              std::string(landmarks::pointInfo(i).name) +
                              ") is not usable (missing or below the preset's confidence " +
                              std::to_string(c.minConfidence) + "): the face's scale needs both eyes");
  c.iodMm = landmarks::interOcularDistance(set);
  if (!(c.iodMm > 1.0)) throw InvalidInputError("regions: the inter-ocular distance is implausible");
  c.scale = c.iodMm / preset.referenceIodMm;

  const Eigen::Matrix3d& R = set.frame.R;
  const Eigen::Vector3d& t = set.frame.t;
  c.V = (mesh.V * R.transpose()).rowwise() + t.transpose();
  const MatX3d n = vertexNormals(mesh);
  c.N = n * R.transpose();

  const Eigen::Index nv = mesh.V.rows();
  c.neighbours.assign(static_cast<std::size_t>(nv), {});
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.F(f, k), b = mesh.F(f, (k + 1) % 3);
      c.neighbours[static_cast<std::size_t>(a)].push_back(b);
      c.neighbours[static_cast<std::size_t>(b)].push_back(a);
    }
  // Each face lists its edge (a, b) once in a's list, so a neighbour listed once is across an open edge.
  c.onBoundary.assign(static_cast<std::size_t>(nv), 0);
  for (std::size_t v = 0; v < c.neighbours.size(); ++v) {
    auto& nb = c.neighbours[v];
    std::sort(nb.begin(), nb.end());
    for (std::size_t i = 0; i < nb.size();) {
      std::size_t j = i;
      while (j < nb.size() && nb[j] == nb[i]) ++j;
      if (j - i == 1) c.onBoundary[v] = 1;
      i = j;
    }
    nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
  }
  return c;
}

std::vector<int> Region::allCore() const {
  std::vector<int> all;
  for (const auto& [name, core] : cores) all.insert(all.end(), core.begin(), core.end());
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  return all;
}

}  // namespace facebooth::regions
