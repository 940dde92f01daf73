// The plane-cut surface path (geodesic.hpp): cut crossings as graph nodes, Dijkstra from p to q.
#include "facebooth/measure/geodesic.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/measure/closest_point.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>
#include <sstream>
#include <unordered_map>
#include <utility>
#include <vector>

namespace facebooth::measure {

namespace {

std::string fmt(const Eigen::Vector3d& p) {
  std::ostringstream s;
  s.precision(2);
  s << std::fixed << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return s.str();
}

std::uint64_t edgeKey(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

}  // namespace

SurfacePathQuery::SurfacePathQuery(const Mesh& mesh) {
  if (mesh.F.rows() == 0) throw InvalidInputError("SurfacePathQuery: the mesh has no triangles");
  tree_ = std::make_unique<ClosestPointQuery>(mesh);  // validates
  V_ = mesh.V;
  F_ = mesh.F;
  Mesh m;
  m.V = mesh.V;
  m.F = mesh.F;
  vertexNormal_ = vertexNormals(m);
  vertexFaces_.assign(static_cast<std::size_t>(V_.rows()), {});
  for (int f = 0; f < F_.rows(); ++f)
    for (int k = 0; k < 3; ++k) vertexFaces_[static_cast<std::size_t>(F_(f, k))].push_back(f);
}

SurfacePathQuery::~SurfacePathQuery() = default;
SurfacePathQuery::SurfacePathQuery(SurfacePathQuery&&) noexcept = default;
SurfacePathQuery& SurfacePathQuery::operator=(SurfacePathQuery&&) noexcept = default;

Eigen::Vector3d SurfacePathQuery::normalAt(int face, const Eigen::Vector3d& barycentric) const {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) n += barycentric[k] * vertexNormal_.row(F_(face, k)).transpose();
  if (n.norm() < 1e-12) n = tree_->faceNormal(face);
  return n.normalized();
}

namespace {
// The points of a tape laid along the polyline: the curve resampled every step/8 of arc and smoothed by a Gaussian of
// σ = step/2 over arc length (odd reflection at the ends, so the ends stay where they are); its length is measured
// over them. Features shorter than about the step (scan roughness) do not lengthen it; a circle of radius R
// shrinks by about σ²/(2R²) of its length. Independent of where the path's nodes fall along it.
std::vector<Eigen::Vector3d> tapePoints(const std::vector<Eigen::Vector3d>& pts, double step) {
  if (pts.size() < 2) return pts;
  std::vector<double> arc(pts.size(), 0.0);
  for (std::size_t i = 1; i < pts.size(); ++i) arc[i] = arc[i - 1] + (pts[i] - pts[i - 1]).norm();
  const double total = arc.back();
  if (total <= 0) return pts;
  const double h = step / 8.0, sigma = step / 2.0;
  const int n = std::max(2, static_cast<int>(std::ceil(total / h)) + 1);
  std::vector<Eigen::Vector3d> u(static_cast<std::size_t>(n));
  std::size_t seg = 0;
  for (int k = 0; k < n; ++k) {
    const double t = total * k / (n - 1);
    while (seg + 2 < pts.size() && arc[seg + 1] < t) ++seg;
    const double len = arc[seg + 1] - arc[seg];
    const double a = len > 0 ? std::clamp((t - arc[seg]) / len, 0.0, 1.0) : 0.0;
    u[static_cast<std::size_t>(k)] = (1 - a) * pts[seg] + a * pts[seg + 1];
  }
  const double dt = total / (n - 1);
  const int half = static_cast<int>(std::ceil(3.0 * sigma / dt));
  std::vector<double> w(static_cast<std::size_t>(half) + 1);
  for (int j = 0; j <= half; ++j) w[static_cast<std::size_t>(j)] = std::exp(-0.5 * (j * dt / sigma) * (j * dt / sigma));
  // Odd reflection about an end e: the point at index -j is 2·u[e] − u[j].
  const auto at = [&](int k) -> Eigen::Vector3d {
    if (k < 0) return 2.0 * u.front() - u[static_cast<std::size_t>(std::min(-k, n - 1))];
    if (k >= n) return 2.0 * u.back() - u[static_cast<std::size_t>(std::max(2 * (n - 1) - k, 0))];
    return u[static_cast<std::size_t>(k)];
  };
  std::vector<Eigen::Vector3d> tape(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double ws = 0;
    for (int j = -half; j <= half; ++j) {
      const double wj = w[static_cast<std::size_t>(std::abs(j))];
      sum += wj * at(k + j);
      ws += wj;
    }
    tape[static_cast<std::size_t>(k)] = sum / ws;
  }
  return tape;
}

double polylineLength(const std::vector<Eigen::Vector3d>& pts) {
  double length = 0;
  for (std::size_t k = 1; k < pts.size(); ++k) length += (pts[k] - pts[k - 1]).norm();
  return length;
}

// The length of the string pulled taut over the polyline from its first to its last point on the side `outward` of
// the plane with normal m: the upper convex hull (Andrew's monotone chain) of the points in the plane's coordinates
// u along the chord, v across it towards outward, over the points with u between the ends.
double tautLength(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& m, const Eigen::Vector3d& outward) {
  const Eigen::Vector3d p = pts.front(), q = pts.back();
  const double chord = (q - p).norm();
  const Eigen::Vector3d c = (q - p) / chord;
  Eigen::Vector3d e = m.cross(c);
  if (e.dot(outward) < 0) e = -e;
  std::vector<Eigen::Vector2d> uv;
  uv.reserve(pts.size());
  for (const Eigen::Vector3d& x : pts) {
    const double u = (x - p).dot(c);
    if (u > 0 && u < chord) uv.emplace_back(u, (x - p).dot(e));
  }
  std::sort(uv.begin(), uv.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() < b.x(); });
  std::vector<Eigen::Vector2d> hull{Eigen::Vector2d(0, 0)};
  uv.emplace_back(chord, 0.0);
  for (const Eigen::Vector2d& x : uv) {
    // Pop while the last two and x do not turn clockwise (x at or above the line through them).
    while (hull.size() >= 2) {
      const Eigen::Vector2d a = hull[hull.size() - 2], b = hull.back();
      if ((b.x() - a.x()) * (x.y() - a.y()) - (b.y() - a.y()) * (x.x() - a.x()) < 0) break;
      hull.pop_back();
    }
    hull.push_back(x);
  }
  double length = 0;
  for (std::size_t k = 1; k < hull.size(); ++k) length += (hull[k] - hull[k - 1]).norm();
  return length;
}
}  // namespace

SurfacePath SurfacePathQuery::path(const Eigen::Vector3d& pIn, const Eigen::Vector3d& qIn,
                                   const SurfacePathOptions& options) const {
  if (!pIn.allFinite() || !qIn.allFinite())
    throw InvalidInputError("surface path: an end point is not finite: " + fmt(pIn) + " -> " + fmt(qIn));
  if (!options.planeNormal.allFinite() || options.searchRadiusMm < 0 || !std::isfinite(options.searchRadiusMm) ||
      options.tapeStepMm < 0 || !std::isfinite(options.tapeStepMm) || options.bridgeGapMm < 0 ||
      !std::isfinite(options.bridgeGapMm) || !options.tautOutward.allFinite())
    throw InvalidInputError(
        "surface path: planeNormal and tautOutward must be finite, searchRadiusMm, bridgeGapMm "
        "and tapeStepMm >= 0");
  const ClosestPointQuery::Hit hp = tree_->closest(pIn);
  const ClosestPointQuery::Hit hq = tree_->closest(qIn);
  const Eigen::Vector3d p = hp.point, q = hq.point;
  SurfacePath out;
  out.chordMm = (q - p).norm();
  if (out.chordMm < 1e-12) {
    out.points = {p, q};
    return out;
  }
  Eigen::Vector3d along = options.planeNormal;
  if (along.squaredNorm() == 0) along = normalAt(hp.face, hp.barycentric) + normalAt(hq.face, hq.barycentric);
  Eigen::Vector3d m = (q - p).cross(along);
  if (along.norm() < 1e-12 || m.norm() < 1e-9 * out.chordMm * along.norm())
    throw InvalidInputError("surface path " + fmt(p) + " -> " + fmt(q) +
                            ": the chord is parallel to the plane direction (or the mean normal is zero), so the "
                            "cutting plane is undefined");
  m.normalize();
  const double radius = options.searchRadiusMm > 0 ? options.searchRadiusMm : out.chordMm + 10.0;
  const Eigen::Vector3d mid = 0.5 * (p + q);
  const double r2 = radius * radius;

  // Node 0 = p, node 1 = q, then one node per crossed edge.
  std::vector<Eigen::Vector3d> node = {p, q};
  std::unordered_map<std::uint64_t, int> edgeNode;
  std::vector<std::vector<std::pair<int, double>>> adj(2);
  const auto side = [&](int v) { return m.dot(V_.row(v).transpose() - p) >= 0; };
  const auto crossing = [&](int a, int b) {
    const std::uint64_t key = edgeKey(a, b);
    auto it = edgeNode.find(key);
    if (it != edgeNode.end()) return it->second;
    const Eigen::Vector3d va = V_.row(a).transpose(), vb = V_.row(b).transpose();
    const double sa = m.dot(va - p), sb = m.dot(vb - p);
    const double t = sa / (sa - sb);  // sa, sb of opposite sides (sa - sb != 0 unless both 0: then t = nan)
    const Eigen::Vector3d x = std::isfinite(t) ? Eigen::Vector3d(va + t * (vb - va)) : va;
    const int id = static_cast<int>(node.size());
    node.push_back(x);
    adj.emplace_back();
    edgeNode.emplace(key, id);
    return id;
  };
  const auto link = [&](int a, int b) {
    const double w = (node[static_cast<std::size_t>(a)] - node[static_cast<std::size_t>(b)]).norm();
    adj[static_cast<std::size_t>(a)].emplace_back(b, w);
    adj[static_cast<std::size_t>(b)].emplace_back(a, w);
  };
  // The crossing nodes of a face (none when it is not cut).
  const auto faceCrossings = [&](int f, int* ids) {
    const int v[3] = {F_(f, 0), F_(f, 1), F_(f, 2)};
    const bool s[3] = {side(v[0]), side(v[1]), side(v[2])};
    int n = 0;
    for (int k = 0; k < 3; ++k)
      if (s[k] != s[(k + 1) % 3]) ids[n++] = crossing(v[k], v[(k + 1) % 3]);
    return n;
  };
  for (int f = 0; f < F_.rows(); ++f) {
    bool near = false;
    for (int k = 0; k < 3 && !near; ++k) near = (V_.row(F_(f, k)).transpose() - mid).squaredNorm() <= r2;
    if (!near) continue;
    int ids[3];
    if (faceCrossings(f, ids) == 2) link(ids[0], ids[1]);
  }
  // Join the end points to the cut: their own face's crossings, else the one-ring's.
  const auto attach = [&](int endNode, int face) {
    int ids[3];
    const int n = faceCrossings(face, ids);
    for (int i = 0; i < n; ++i) link(endNode, ids[i]);
    if (n > 0) return;
    for (int k = 0; k < 3; ++k)
      for (int g : vertexFaces_[static_cast<std::size_t>(F_(face, k))]) {
        const int ng = faceCrossings(g, ids);
        for (int i = 0; i < ng; ++i) link(endNode, ids[i]);
      }
  };
  attach(0, hp.face);
  attach(1, hq.face);
  if (hp.face == hq.face) link(0, 1);
  // Bridges over holes: the loose ends of the cut (crossing nodes with one neighbour, and p or q when alone).
  std::vector<std::pair<int, int>> bridges;
  if (options.bridgeGapMm > 0) {
    std::vector<int> ends;
    for (std::size_t i = 0; i < node.size(); ++i)
      if ((i < 2 && adj[i].empty()) || (i >= 2 && adj[i].size() == 1)) ends.push_back(static_cast<int>(i));
    const double g2 = options.bridgeGapMm * options.bridgeGapMm;
    for (std::size_t a = 0; a < ends.size(); ++a)
      for (std::size_t b = a + 1; b < ends.size(); ++b)
        if ((node[static_cast<std::size_t>(ends[a])] - node[static_cast<std::size_t>(ends[b])]).squaredNorm() <= g2)
          bridges.emplace_back(ends[a], ends[b]);
    for (const auto& [a, b] : bridges) link(a, b);
  }
  const auto isBridge = [&](int a, int b) {
    if (a > b) std::swap(a, b);
    for (const auto& [x, y] : bridges)
      if (std::min(x, y) == a && std::max(x, y) == b) return true;
    return false;
  };

  // Dijkstra from p (0) to q (1).
  const std::size_t n = node.size();
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<int> prev(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  dist[0] = 0;
  heap.emplace(0.0, 0);
  while (!heap.empty()) {
    const auto [d, u] = heap.top();
    heap.pop();
    if (d > dist[static_cast<std::size_t>(u)]) continue;
    if (u == 1) break;
    for (const auto& [v, w] : adj[static_cast<std::size_t>(u)]) {
      if (d + w < dist[static_cast<std::size_t>(v)]) {
        dist[static_cast<std::size_t>(v)] = d + w;
        prev[static_cast<std::size_t>(v)] = u;
        heap.emplace(d + w, v);
      }
    }
  }
  if (!std::isfinite(dist[1])) {
    std::ostringstream s;
    s << "surface path " << fmt(p) << " -> " << fmt(q) << ": the plane cut does not connect the two points on the "
      << "surface within " << radius << " mm of their midpoint (a hole, the mesh border or a separate part lies "
      << "between them)";
    throw SolverError(s.str());
  }
  out.lengthMm = dist[1];
  for (int u = 1; u != -1; u = prev[static_cast<std::size_t>(u)]) {
    out.points.push_back(node[static_cast<std::size_t>(u)]);
    const int v = prev[static_cast<std::size_t>(u)];
    if (v != -1 && !bridges.empty() && isBridge(u, v))
      out.bridgedMm += (node[static_cast<std::size_t>(u)] - node[static_cast<std::size_t>(v)]).norm();
  }
  std::reverse(out.points.begin(), out.points.end());
  if (options.tautOutward.squaredNorm() > 0) {
    const Eigen::Vector3d across = m.cross(q - p);
    if (std::abs(across.normalized().dot(options.tautOutward.normalized())) < 1e-6)
      throw InvalidInputError(
          "surface path: tautOutward lies in the cutting plane's normal and chord, so no side of "
          "the path is outward");
    out.lengthMm = tautLength(options.tapeStepMm > 0 ? tapePoints(out.points, options.tapeStepMm) : out.points, m,
                              options.tautOutward);
  } else if (options.tapeStepMm > 0) {
    out.lengthMm = polylineLength(tapePoints(out.points, options.tapeStepMm));
  }
  return out;
}

double surfaceDistance(const Mesh& mesh, const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                       const SurfacePathOptions& options) {
  return SurfacePathQuery(mesh).path(p, q, options).lengthMm;
}

}  // namespace facebooth::measure
