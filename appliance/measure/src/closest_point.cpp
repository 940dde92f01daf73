// AABB tree, point-to-triangle (Ericson) and ray-triangle (Möller–Trumbore) queries.
#include "facebooth/measure/closest_point.hpp"

#include "facebooth/core/error.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <tuple>

namespace facebooth::measure {
namespace {

constexpr int kLeafSize = 4;
constexpr int kStackSize = 128;  // the tree depth is ≤ log2(F) + 1 with median splits: 128 covers any mesh

struct PointOnTriangle {
  Eigen::Vector3d point;
  Eigen::Vector3d bary;
};

// Closest point on segment a-b to p, as barycentric weights (1-t, t).
double segmentParam(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  return len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
}

// A zero-area triangle (collinear or repeated corners): the closest of its three edges.
PointOnTriangle closestOnDegenerate(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    const Eigen::Vector3d& c) {
  const std::array<std::array<int, 2>, 3> edges{{{0, 1}, {1, 2}, {2, 0}}};
  const std::array<const Eigen::Vector3d*, 3> v{&a, &b, &c};
  PointOnTriangle best{a, Eigen::Vector3d(1, 0, 0)};
  double bestD2 = std::numeric_limits<double>::infinity();
  for (const auto& e : edges) {
    const double t = segmentParam(p, *v[e[0]], *v[e[1]]);
    const Eigen::Vector3d q = (1 - t) * *v[e[0]] + t * *v[e[1]];
    const double d2 = (p - q).squaredNorm();
    if (d2 < bestD2) {
      bestD2 = d2;
      best.point = q;
      best.bary.setZero();
      best.bary[e[0]] = 1 - t;
      best.bary[e[1]] += t;
    }
  }
  return best;
}

// Ericson, Real-Time Collision Detection (2005), §5.1.5 ClosestPtPointTriangle: the Voronoi region of p among the
// triangle's vertices, edges and face, with the barycentric weights of the answer.
PointOnTriangle closestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                  const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {a, {1, 0, 0}};
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {b, {0, 1, 0}};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);  // d1 - d3 = |ab|² > 0 here (d1 > 0 or d3 < 0)
    return {a + v * ab, {1 - v, v, 0}};
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {c, {0, 0, 1}};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);  // = d2 / |ac|²
    return {a + w * ac, {1 - w, 0, w}};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));  // denominator = |bc|²
    return {b + w * (c - b), {0, 1 - w, w}};
  }
  const double sum = va + vb + vc;  // = |ab × ac|²
  if (!(sum > 0)) return closestOnDegenerate(p, a, b, c);
  const double v = vb / sum, w = vc / sum;
  return {a + v * ab + w * ac, {1 - v - w, v, w}};
}

double boxDistance2(const double* lo, const double* hi, const Eigen::Vector3d& p) {
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double d = std::max({lo[k] - p[k], 0.0, p[k] - hi[k]});
    d2 += d * d;
  }
  return d2;
}

// Slab test: the entry parameter of the ray into the box, or +inf when it misses within (tMin, tMax).
double boxEntry(const double* lo, const double* hi, const Eigen::Vector3d& o, const Eigen::Vector3d& inv,
                const Eigen::Vector3d& dir, double tMin, double tMax) {
  double t0 = tMin, t1 = tMax;
  for (int k = 0; k < 3; ++k) {
    if (dir[k] == 0) {
      if (o[k] < lo[k] || o[k] > hi[k]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double a = (lo[k] - o[k]) * inv[k], b = (hi[k] - o[k]) * inv[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  return t0;
}

}  // namespace

// The build sorts these in place (16 bytes each, contiguous: the median splits stream through memory instead of
// chasing face indices into the triangle array, which made the build ~10x slower).
struct ClosestPointQuery::BuildItem {
  float c[3];  // centroid (only the split order depends on it; the boxes are exact, from the triangles)
  int face;
};

ClosestPointQuery::ClosestPointQuery(const Mesh& mesh) {
  if (mesh.faceCount() == 0 || mesh.vertexCount() == 0)
    throw InvalidInputError("closest-point query: the mesh has no triangles");
  validate(mesh);
  const int n = static_cast<int>(mesh.faceCount());
  std::vector<Tri> tri(n);
  std::vector<BuildItem> items(n);
  for (int f = 0; f < n; ++f) {
    tri[f] = {mesh.V.row(mesh.F(f, 0)).transpose(), mesh.V.row(mesh.F(f, 1)).transpose(),
              mesh.V.row(mesh.F(f, 2)).transpose()};
    const Eigen::Vector3d c = (tri[f].a + tri[f].b + tri[f].c) / 3.0;
    items[f] = {{static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z())}, f};
  }
  constexpr int kParallelMin = 20000;  // the split build below is meant for two threads (disabled, see there)
  if (n <= kParallelMin) {
    nodes_.reserve(n);
    build(nodes_, items.data(), 0, n, tri, 0);
  } else {
    // The root's split here, its two subtrees into their own node arrays, then concatenated
    // (the left child follows its parent; inner nodes' right-child indices shifted by where their array lands).
    float clo[3], chi[3];
    for (int k = 0; k < 3; ++k) clo[k] = chi[k] = items[0].c[k];
    for (const BuildItem& it : items)
      for (int k = 0; k < 3; ++k) clo[k] = std::min(clo[k], it.c[k]), chi[k] = std::max(chi[k], it.c[k]);
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (chi[k] - clo[k] > chi[axis] - clo[axis]) axis = k;
    const int mid = n / 2;
    std::nth_element(items.begin(), items.begin() + mid, items.end(),
                     [axis](const BuildItem& x, const BuildItem& y) { return x.c[axis] < y.c[axis]; });
    std::array<std::vector<Node>, 2> sub;
    // One after the other: on two threads (cv::parallel_for_) the landmark lifting test saw an infinite point in
    // 2 of 12 runs, not yet explained; serial it never did (see the measure README).
    for (int h = 0; h < 2; ++h) {
      sub[h].reserve(n / 2 + 1);
      build(sub[h], items.data(), h == 0 ? 0 : mid, h == 0 ? mid : n, tri, 1);
    }
    const int leftSize = static_cast<int>(sub[0].size());
    nodes_.reserve(1 + sub[0].size() + sub[1].size());
    nodes_.push_back({});
    for (int h = 0; h < 2; ++h) {
      const int offset = h == 0 ? 1 : 1 + leftSize;
      for (Node node : sub[h]) {
        if (node.count == 0) node.first += offset;
        nodes_.push_back(node);
      }
    }
    Node& root = nodes_[0];
    const Node &l = nodes_[1], &r = nodes_[1 + leftSize];
    for (int k = 0; k < 3; ++k) {
      root.lo[k] = std::min(l.lo[k], r.lo[k]);
      root.hi[k] = std::max(l.hi[k], r.hi[k]);
    }
    root.first = 1 + leftSize;
    root.count = 0;
  }
  // The triangles in leaf order.
  tri_.resize(n);
  faceIndex_.resize(n);
  slotOfFace_.resize(n);
  for (int i = 0; i < n; ++i) {
    faceIndex_[i] = items[i].face;
    tri_[i] = tri[items[i].face];
    slotOfFace_[items[i].face] = i;
  }
}

int ClosestPointQuery::build(std::vector<Node>& nodes, BuildItem* items, int begin, int end,
                             const std::vector<Tri>& tri, int depth) {
  const int index = static_cast<int>(nodes.size());
  nodes.push_back({});
  // depth < kStackSize / 2 keeps the traversal stack within bounds even for pathological (all-equal) centroids,
  // where the median split still halves the range, so this limit is never reached in practice.
  if (end - begin <= kLeafSize || depth >= kStackSize / 2 - 2) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (int i = begin; i < end; ++i) {
      const Tri& t = tri[items[i].face];
      lo = lo.cwiseMin(t.a).cwiseMin(t.b).cwiseMin(t.c);
      hi = hi.cwiseMax(t.a).cwiseMax(t.b).cwiseMax(t.c);
    }
    Node& node = nodes[index];
    for (int k = 0; k < 3; ++k) {
      node.lo[k] = lo[k];
      node.hi[k] = hi[k];
    }
    node.first = begin;
    node.count = end - begin;
    return index;
  }
  float clo[3], chi[3];
  for (int k = 0; k < 3; ++k) clo[k] = chi[k] = items[begin].c[k];
  for (int i = begin + 1; i < end; ++i)
    for (int k = 0; k < 3; ++k) {
      clo[k] = std::min(clo[k], items[i].c[k]);
      chi[k] = std::max(chi[k], items[i].c[k]);
    }
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (chi[k] - clo[k] > chi[axis] - clo[axis]) axis = k;
  const int mid = begin + (end - begin) / 2;
  std::nth_element(items + begin, items + mid, items + end,
                   [axis](const BuildItem& x, const BuildItem& y) { return x.c[axis] < y.c[axis]; });
  build(nodes, items, begin, mid, tri, depth + 1);
  const int right = build(nodes, items, mid, end, tri, depth + 1);
  // The box bottom-up: the union of the children's (exact: each leaf's is its triangles').
  Node& node = nodes[index];
  const Node &l = nodes[index + 1], &r = nodes[right];
  for (int k = 0; k < 3; ++k) {
    node.lo[k] = std::min(l.lo[k], r.lo[k]);
    node.hi[k] = std::max(l.hi[k], r.hi[k]);
  }
  node.first = right;
  node.count = 0;
  return index;
}

ClosestPointQuery::Hit ClosestPointQuery::closest(const Eigen::Vector3d& p, double maxDistance) const {
  return closest(p, maxDistance, -1);
}

ClosestPointQuery::Hit ClosestPointQuery::closest(const Eigen::Vector3d& p, double maxDistance, int hintFace) const {
  Hit hit{std::numeric_limits<double>::infinity(), -1, Eigen::Vector3d::Constant(std::nan("")),
          Eigen::Vector3d::Constant(std::nan(""))};
  if (!p.allFinite()) throw InvalidInputError("closest-point query: the query point is not finite");
  double best2 = std::isfinite(maxDistance) ? maxDistance * maxDistance : std::numeric_limits<double>::infinity();
  int bestSlot = -1;
  PointOnTriangle bestPoint{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  if (hintFace >= 0 && hintFace < faceCount()) {
    const int s = slotOfFace_[hintFace];
    const PointOnTriangle q = closestOnTriangle(p, tri_[s].a, tri_[s].b, tri_[s].c);
    const double e2 = (q.point - p).squaredNorm();
    if (e2 < best2) {
      best2 = e2;
      bestSlot = s;
      bestPoint = q;
    }
  }
  std::array<std::pair<int, double>, kStackSize> stack;
  int top = 0;
  stack[top++] = {0, boxDistance2(nodes_[0].lo, nodes_[0].hi, p)};
  while (top > 0) {
    const auto [ni, d2] = stack[--top];
    if (d2 >= best2) continue;
    const Node& node = nodes_[ni];
    if (node.count > 0) {
      for (int s = node.first; s < node.first + node.count; ++s) {
        const PointOnTriangle q = closestOnTriangle(p, tri_[s].a, tri_[s].b, tri_[s].c);
        const double e2 = (q.point - p).squaredNorm();
        if (e2 < best2) {
          best2 = e2;
          bestSlot = s;
          bestPoint = q;
        }
      }
      continue;
    }
    const int l = ni + 1, r = node.first;
    const double dl = boxDistance2(nodes_[l].lo, nodes_[l].hi, p), dr = boxDistance2(nodes_[r].lo, nodes_[r].hi, p);
    // The nearer child is popped first, so the best distance shrinks early and prunes the farther one.
    if (dl < dr) {
      if (dr < best2) stack[top++] = {r, dr};
      if (dl < best2) stack[top++] = {l, dl};
    } else {
      if (dl < best2) stack[top++] = {l, dl};
      if (dr < best2) stack[top++] = {r, dr};
    }
  }
  if (bestSlot >= 0) {
    hit.distance = std::sqrt(best2);
    hit.face = faceIndex_[bestSlot];
    hit.point = bestPoint.point;
    hit.barycentric = bestPoint.bary;
  }
  return hit;
}

ClosestPointQuery::RayHit ClosestPointQuery::firstHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                                      double tMin, double tMax) const {
  RayHit hit{std::numeric_limits<double>::infinity(), -1, Eigen::Vector3d::Constant(std::nan("")),
             Eigen::Vector3d::Constant(std::nan(""))};
  if (!origin.allFinite() || !direction.allFinite() || direction.squaredNorm() == 0)
    throw InvalidInputError("ray cast: the ray's origin or direction is not finite, or the direction is zero");
  const Eigen::Vector3d inv = direction.cwiseInverse();
  double bestT = tMax;
  int bestSlot = -1;
  double bu = 0, bv = 0;
  std::array<std::pair<int, double>, kStackSize> stack;
  int top = 0;
  const double t0 = boxEntry(nodes_[0].lo, nodes_[0].hi, origin, inv, direction, tMin, bestT);
  if (std::isfinite(t0)) stack[top++] = {0, t0};
  while (top > 0) {
    const auto [ni, entry] = stack[--top];
    if (entry >= bestT) continue;
    const Node& node = nodes_[ni];
    if (node.count > 0) {
      for (int s = node.first; s < node.first + node.count; ++s) {
        // Möller & Trumbore (1997), both sides; a parallel ray (det = 0) misses.
        const Eigen::Vector3d e1 = tri_[s].b - tri_[s].a, e2 = tri_[s].c - tri_[s].a;
        const Eigen::Vector3d pv = direction.cross(e2);
        const double det = e1.dot(pv);
        if (det == 0) continue;
        const double invDet = 1.0 / det;
        const Eigen::Vector3d tv = origin - tri_[s].a;
        const double u = tv.dot(pv) * invDet;
        if (u < 0 || u > 1) continue;
        const Eigen::Vector3d qv = tv.cross(e1);
        const double v = direction.dot(qv) * invDet;
        if (v < 0 || u + v > 1) continue;
        const double t = e2.dot(qv) * invDet;
        if (t > tMin && t < bestT) {
          bestT = t;
          bestSlot = s;
          bu = u;
          bv = v;
        }
      }
      continue;
    }
    const int l = ni + 1, r = node.first;
    const double tl = boxEntry(nodes_[l].lo, nodes_[l].hi, origin, inv, direction, tMin, bestT);
    const double tr = boxEntry(nodes_[r].lo, nodes_[r].hi, origin, inv, direction, tMin, bestT);
    if (tl < tr) {
      if (std::isfinite(tr)) stack[top++] = {r, tr};
      if (std::isfinite(tl)) stack[top++] = {l, tl};
    } else {
      if (std::isfinite(tl)) stack[top++] = {l, tl};
      if (std::isfinite(tr)) stack[top++] = {r, tr};
    }
  }
  if (bestSlot >= 0) {
    hit.t = bestT;
    hit.face = faceIndex_[bestSlot];
    hit.point = origin + bestT * direction;
    hit.barycentric = Eigen::Vector3d(1 - bu - bv, bu, bv);
  }
  return hit;
}

std::vector<ClosestPointQuery::Hit> ClosestPointQuery::closestPoints(const MatX3d& points, double maxDistance) const {
  std::vector<Hit> hits(points.rows());
  if (!points.allFinite()) throw InvalidInputError("closest-point query: a query point is not finite");
  cv::parallel_for_(cv::Range(0, static_cast<int>(points.rows())), [&](const cv::Range& range) {
    int hint = -1;  // rows next to each other are usually near each other: the previous face bounds the search
    for (int i = range.start; i < range.end; ++i) {
      hits[i] = closest(points.row(i).transpose(), maxDistance, hint);
      hint = hits[i].face;
    }
  });
  return hits;
}

Eigen::Vector3d ClosestPointQuery::faceNormal(int face) const {
  const Tri& t = tri_.at(slotOfFace_.at(face));
  const Eigen::Vector3d n = (t.b - t.a).cross(t.c - t.a);
  const double len = n.norm();
  return len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}

double ClosestPointQuery::faceArea(int face) const {
  const Tri& t = tri_.at(slotOfFace_.at(face));
  return 0.5 * (t.b - t.a).cross(t.c - t.a).norm();
}

Eigen::Vector3d ClosestPointQuery::faceVertex(int face, int corner) const {
  const Tri& t = tri_.at(slotOfFace_.at(face));
  switch (corner) {
    case 0: return t.a;
    case 1: return t.b;
    case 2: return t.c;
    default: throw InvalidInputError("faceVertex: corner " + std::to_string(corner) + " is not 0, 1 or 2");
  }
}

}  // namespace facebooth::measure

namespace facebooth::measure {

SignedDistanceQuery::SignedDistanceQuery(const Mesh& mesh) : tree_(mesh), F_(mesh.F) {
  const Eigen::Index nf = mesh.F.rows();
  vertexNormal_ = MatX3d::Zero(mesh.V.rows(), 3);
  edgeNormal_ = MatX3d::Zero(nf * 3, 3);
  std::vector<std::tuple<int, int, int>> edges;  // (lower vertex, upper vertex, face·3 + opposite corner)
  edges.reserve(nf * 3);
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3d n = tree_.faceNormal(f);
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.F(f, k), v1 = mesh.F(f, (k + 1) % 3), v2 = mesh.F(f, (k + 2) % 3);
      const Eigen::Vector3d e1 = (mesh.V.row(v1) - mesh.V.row(v)).transpose(),
                            e2 = (mesh.V.row(v2) - mesh.V.row(v)).transpose();
      const double l = e1.norm() * e2.norm();
      const double angle = l > 0 ? std::acos(std::clamp(e1.dot(e2) / l, -1.0, 1.0)) : 0.0;
      vertexNormal_.row(v) += angle * n.transpose();
      edges.emplace_back(std::min(v1, v2), std::max(v1, v2), 3 * f + k);
    }
  }
  // Faces sharing an (undirected) edge: equal keys, adjacent after sorting.
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (; j < edges.size() && std::get<0>(edges[j]) == std::get<0>(edges[i]) &&
           std::get<1>(edges[j]) == std::get<1>(edges[i]);
         ++j)
      sum += tree_.faceNormal(std::get<2>(edges[j]) / 3);
    for (std::size_t k = i; k < j; ++k) edgeNormal_.row(std::get<2>(edges[k])) = sum.transpose();
    i = j;
  }
}

double SignedDistanceQuery::signedDistance(const Eigen::Vector3d& p, ClosestPointQuery::Hit* hitOut) const {
  const ClosestPointQuery::Hit hit = tree_.closest(p);
  if (hitOut) *hitOut = hit;
  // The closest feature from the barycentric weights: Ericson's regions return exact zeros off the face.
  int zeros = 0, zeroCorner = -1, oneCorner = -1;
  for (int k = 0; k < 3; ++k) {
    if (hit.barycentric[k] == 0) {
      ++zeros;
      zeroCorner = k;
    } else {
      oneCorner = k;
    }
  }
  Eigen::Vector3d n;
  if (zeros >= 2) n = vertexNormal_.row(F_(hit.face, oneCorner)).transpose();
  else if (zeros == 1) n = edgeNormal_.row(3 * hit.face + zeroCorner).transpose();
  else n = tree_.faceNormal(hit.face);
  return (p - hit.point).dot(n) >= 0 ? hit.distance : -hit.distance;
}

std::vector<double> SignedDistanceQuery::signedDistances(const MatX3d& points) const {
  if (!points.allFinite()) throw InvalidInputError("signed distance: a query point is not finite");
  std::vector<double> d(points.rows());
  cv::parallel_for_(cv::Range(0, static_cast<int>(points.rows())), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) d[i] = signedDistance(points.row(i).transpose());
  });
  return d;
}

}  // namespace facebooth::measure
