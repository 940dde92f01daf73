// The shared machinery of the part selections (selection.hpp).
#include "selection.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/landmarks/points.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <queue>
#include <sstream>

namespace facebooth::regions::detail {

std::array<double, 3> fitParabola(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size() || x.size() < 3) throw SolverError("fitParabola: needs at least 3 points");
  // Centred and scaled for conditioning.
  double mean = 0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  double spread = 0;
  for (double v : x) spread = std::max(spread, std::abs(v - mean));
  if (!(spread > 1e-9)) throw SolverError("fitParabola: the points share one x");
  Eigen::MatrixXd A(static_cast<Eigen::Index>(x.size()), 3);
  Eigen::VectorXd b(static_cast<Eigen::Index>(x.size()));
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double u = (x[i] - mean) / spread;
    A.row(static_cast<Eigen::Index>(i)) << u * u, u, 1.0;
    b(static_cast<Eigen::Index>(i)) = y[i];
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (qr.rank() < 3) throw SolverError("fitParabola: fewer than 3 distinct x");
  const Eigen::Vector3d q = qr.solve(b);
  // y = q0 u^2 + q1 u + q2 with u = (x - m)/s.
  const double s = spread, m = mean;
  const double a = q(0) / (s * s);
  const double bb = q(1) / s - 2 * q(0) * m / (s * s);
  const double c = q(0) * m * m / (s * s) - q(1) * m / s + q(2);
  return {a, bb, c};
}

bool insidePolygon(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& p, double margin) {
  bool inside = false;
  const std::size_t n = polygon.size();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      inside = !inside;
    if (margin > 0) {
      const Eigen::Vector2d ab = b - a;
      const double len2 = ab.squaredNorm();
      const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
      best = std::min(best, (a + t * ab - p).norm());
    }
  }
  return inside || (margin > 0 && best <= margin);
}

PartBuilder::PartBuilder(std::string part, const FaceContext& face, const Preset& preset)
    : part_(std::move(part)), face_(face), preset_(preset) {
  region_.part = part_;
  inCore_.assign(static_cast<std::size_t>(face_.V.rows()), 0);
}

double PartBuilder::mm(std::string_view key) const { return face_.mm(value(key)); }

double PartBuilder::value(std::string_view key) const { return preset_.get(part_ + "." + std::string(key)); }

void PartBuilder::fail(const std::string& why) {
  if (region_.unavailable.empty()) region_.unavailable = why;
}

bool PartBuilder::require(std::initializer_list<int> points) {
  for (const int i : points) {
    if (face_.usable(i)) {
      const landmarks::Landmark& p = face_.landmarks[i];
      if (p.confidence < 0.5) {
        std::ostringstream n;
        n << "uses landmark " << i << " (" << landmarks::pointInfo(i).name << ") at confidence " << p.confidence;
        if (!p.flags.empty()) {
          n << " (";
          for (std::size_t k = 0; k < p.flags.size(); ++k) n << (k ? ", " : "") << p.flags[k];
          n << ")";
        }
        note(n.str());
      }
      continue;
    }
    const landmarks::Landmark& p = face_.landmarks[i];
    std::ostringstream why;
    why << "needs landmark " << i << " (" << landmarks::pointInfo(i).name << "), which is ";
    if (!p.usable() || !p.rigMm.allFinite())
      why << "missing";
    else
      why << "below the preset's confidence threshold (" << p.confidence << " < " << face_.minConfidence << ")";
    fail(why.str());
    return false;
  }
  return true;
}

std::vector<char> PartBuilder::nearBoundary(double mm) const {
  const std::size_t n = static_cast<std::size_t>(face_.V.rows());
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  for (std::size_t v = 0; v < n; ++v)
    if (face_.onBoundary[v]) dist[v] = 0;
  edgePathDistances(face_, dist, nullptr, mm);
  std::vector<char> out(n, 0);
  for (std::size_t v = 0; v < n; ++v) out[v] = static_cast<char>(dist[v] < mm);
  return out;
}

std::vector<char> PartBuilder::candidates(const Inside& inside, double maxFacingDeg) const {
  const double cosMax = std::cos(maxFacingDeg * std::numbers::pi / 180.0);
  const Eigen::Index n = face_.V.rows();
  std::vector<char> mask(static_cast<std::size_t>(n), 0);
  for (Eigen::Index v = 0; v < n; ++v) {
    if (inCore_[static_cast<std::size_t>(v)]) continue;
    const Eigen::Vector3d nv = face_.N.row(v).transpose();
    if (nv.squaredNorm() < 0.25 || nv.z() <= cosMax) continue;  // no normal (isolated), or facing away
    if (inside(face_.V.row(v).transpose())) mask[static_cast<std::size_t>(v)] = 1;
  }
  return mask;
}

int PartBuilder::nearestCandidate(const std::vector<char>& mask, const Seed& seed, double* distance) const {
  int best = -1;
  double bestD2 = std::numeric_limits<double>::infinity();
  for (Eigen::Index v = 0; v < face_.V.rows(); ++v) {
    if (!mask[static_cast<std::size_t>(v)]) continue;
    Eigen::Vector3d d = face_.V.row(v).transpose() - seed.point;
    if (seed.planar) d.z() = 0;
    const double d2 = d.squaredNorm();
    if (d2 < bestD2) {
      bestD2 = d2;
      best = static_cast<int>(v);
    }
  }
  *distance = std::sqrt(bestD2);
  return best;
}

std::vector<char> PartBuilder::floodFill(const std::vector<char>& mask, const std::vector<int>& seeds) const {
  std::vector<char> reached(mask.size(), 0);
  std::vector<int> stack;
  for (const int s : seeds)
    if (mask[static_cast<std::size_t>(s)] && !reached[static_cast<std::size_t>(s)]) {
      reached[static_cast<std::size_t>(s)] = 1;
      stack.push_back(s);
    }
  while (!stack.empty()) {
    const int v = stack.back();
    stack.pop_back();
    for (const int w : face_.neighbours[static_cast<std::size_t>(v)])
      if (mask[static_cast<std::size_t>(w)] && !reached[static_cast<std::size_t>(w)]) {
        reached[static_cast<std::size_t>(w)] = 1;
        stack.push_back(w);
      }
  }
  return reached;
}

bool PartBuilder::addCore(const std::string& name, std::vector<char> mask, const std::vector<Seed>& seeds,
                          const std::string& eq) {
  if (failed()) return false;
  const std::string label = name.empty() ? "the core" : "core \"" + name + "\"";
  for (std::size_t v = 0; v < mask.size(); ++v)
    if (inCore_[v]) mask[v] = 0;
  const double reach = face_.mm(preset_.get("general.seed_max_mm"));
  std::vector<int> seedVertices;
  std::vector<std::string> unreached;  // spare seeds out of reach
  for (const Seed& s : seeds) {
    double d = 0;
    const int v = nearestCandidate(mask, s, &d);
    if (v < 0) {
      fail(label + " is empty: no vertex facing the camera lies in the box of eq. " + eq);
      return false;
    }
    if (d > reach) {
      std::ostringstream why;
      why << label << ": the scan has no surface within " << reach << " mm of " << s.label << " in the box of eq. "
          << eq << " (nearest " << d << " mm): it does not reach there";
      if (!s.spare) {
        fail(why.str());
        return false;
      }
      unreached.push_back(why.str());
      continue;
    }
    seedVertices.push_back(v);
  }
  if (seedVertices.empty()) {
    fail(unreached.front());
    return false;
  }
  for (const std::string& why : unreached) note(why + "; grown from its other landmark (the scan ends there)");
  const std::vector<char> reached = floodFill(mask, seedVertices);
  std::vector<int> core;
  std::size_t dropped = 0;
  for (std::size_t v = 0; v < reached.size(); ++v) {
    if (reached[v]) {
      core.push_back(static_cast<int>(v));
      inCore_[v] = 1;
    } else if (mask[v]) {
      ++dropped;
    }
  }
  if (dropped > 0) {
    std::ostringstream n;
    n << label << ": " << dropped << " vertices inside the box but not connected to its seeds dropped";
    note(n.str());
  }
  region_.cores[name] = std::move(core);
  return true;
}

// Enclosed fixed pieces up to this many vertices join the transition (setTransition). On the scans single vertices
// do all the good (1, 3, 5, 10 or 20 give the same seams); up to 0.5 % of the part (100 on fran360's forehead, whose
// ragged top edge then joined the band) folded the forehead at +4 mm.
constexpr std::size_t kMaxIslandVertices = 10;

void PartBuilder::setTransition(const std::vector<char>& mask, const std::string& eq) {
  if (failed()) return;
  const std::size_t n = mask.size();
  // The pieces of the box connected to the cores.
  std::vector<char> through(n, 0);
  std::vector<int> seeds;
  for (std::size_t v = 0; v < n; ++v) {
    through[v] = static_cast<char>(mask[v] || inCore_[v]);
    if (inCore_[v]) seeds.push_back(static_cast<int>(v));
  }
  std::vector<char> inT = floodFill(through, seeds);
  for (std::size_t v = 0; v < n; ++v)
    if (inCore_[v]) inT[v] = 0;
  std::size_t touching = 0;
  for (const int c : seeds)
    for (const int w : face_.neighbours[static_cast<std::size_t>(c)])
      if (!inCore_[static_cast<std::size_t>(w)] && !inT[static_cast<std::size_t>(w)]) {
        ++touching;
        break;
      }
  // The ring: Dijkstra over edge lengths and a hop count from every core vertex, through any vertex.
  // A part may widen its own ring ("<part>.ring_mm"; the masseter's plateau push).
  const std::string ownRing = part_ + ".ring_mm";
  const double ringMm = face_.mm(preset_.get(preset_.values.count(ownRing) ? ownRing : "general.ring_mm"));
  const int ringEdges = static_cast<int>(preset_.get("general.ring_min_edges"));
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<int> hops(n, std::numeric_limits<int>::max());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (const int c : seeds) {
    dist[static_cast<std::size_t>(c)] = 0;
    queue.emplace(0.0, c);
  }
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[static_cast<std::size_t>(v)] || d > ringMm) continue;
    for (const int w : face_.neighbours[static_cast<std::size_t>(v)]) {
      const double nd = d + (face_.V.row(w) - face_.V.row(v)).norm();
      if (nd < dist[static_cast<std::size_t>(w)] && nd <= ringMm) {
        dist[static_cast<std::size_t>(w)] = nd;
        queue.emplace(nd, w);
      }
    }
  }
  std::vector<int> frontier = seeds;
  for (const int c : seeds) hops[static_cast<std::size_t>(c)] = 0;
  for (int h = 1; h <= ringEdges; ++h) {
    std::vector<int> next;
    for (const int v : frontier)
      for (const int w : face_.neighbours[static_cast<std::size_t>(v)])
        if (hops[static_cast<std::size_t>(w)] > h) {
          hops[static_cast<std::size_t>(w)] = h;
          next.push_back(w);
        }
    frontier = std::move(next);
  }
  std::size_t added = 0;
  for (std::size_t v = 0; v < n; ++v) {
    if (inCore_[v] || inT[v]) continue;
    if (dist[v] <= ringMm || hops[v] <= ringEdges) {
      inT[v] = 1;
      ++added;
    }
  }
  // Islands: a few fixed vertices enclosed by the part (every neighbour outside them is core or transition; an open
  // edge may bound them too), left out of the box by the facing test at a ragged scan edge or by a dent. The band
  // would pin each to zero inside the moving surface, a dimple the solve has to bend around (fran360, chin length:
  // one such vertex on the scan's edge below the chin, 8.4 degrees at a third of the range). They join the
  // transition; larger enclosed pieces (an eye opening inside the eyes' ring, a ragged scan edge) stay fixed.
  std::size_t islands = 0, islandVertices = 0;
  {
    const auto inPart = [&](std::size_t v) { return inCore_[v] || inT[v]; };
    std::vector<int> visit(n, -1);  // the start vertex of the search that reached each fixed vertex
    std::vector<int> piece;
    for (std::size_t start = 0; start < n; ++start) {
      if (visit[start] >= 0 || inPart(start)) continue;
      bool nextToPart = false;  // only pieces next to the part
      for (const int w : face_.neighbours[start]) nextToPart = nextToPart || inPart(static_cast<std::size_t>(w));
      if (!nextToPart) continue;
      piece.assign(1, static_cast<int>(start));
      visit[start] = static_cast<int>(start);
      bool enclosed = true;
      for (std::size_t k = 0; k < piece.size() && enclosed; ++k)
        for (const int w : face_.neighbours[static_cast<std::size_t>(piece[k])]) {
          const auto u = static_cast<std::size_t>(w);
          if (inPart(u) || visit[u] == static_cast<int>(start)) continue;
          // Too large, or reaching a piece an earlier search left as too large.
          if (visit[u] >= 0 || piece.size() >= kMaxIslandVertices) {
            enclosed = false;
            break;
          }
          visit[u] = static_cast<int>(start);
          piece.push_back(w);
        }
      if (!enclosed) continue;
      ++islands;
      islandVertices += piece.size();
      for (const int v : piece) inT[static_cast<std::size_t>(v)] = 1;
    }
  }
  if (islands > 0) {
    std::ostringstream s;
    s << islands << " enclosed fixed piece(s) of " << islandVertices << " vertices joined the transition";
    note(s.str());
  }
  if (touching > 0) {
    std::ostringstream s;
    s << "the transition box of eq. " << eq << " left " << touching
      << " core vertices next to fixed ones; transition grown by the ring (" << ringMm << " mm / " << ringEdges
      << " edges around the core: " << added << " vertices)";
    note(s.str());
  }
  region_.transition.clear();
  for (std::size_t v = 0; v < n; ++v)
    if (inT[v]) region_.transition.push_back(static_cast<int>(v));
}

Region PartBuilder::finish() {
  if (failed()) {
    region_.cores.clear();
    region_.transition.clear();
    region_.weights.clear();
    return region_;
  }
  const std::size_t n = inCore_.size();
  std::vector<char> inT(n, 0);
  for (const int v : region_.transition) inT[static_cast<std::size_t>(v)] = 1;
  for (auto& [name, core] : region_.cores) {
    if (core.empty()) {
      fail((name.empty() ? std::string("the core") : "core \"" + name + "\"") + " is empty");
      return finish();
    }
    // Weights: the edge-path distance into the core from the transition vertices that border it.
    std::vector<char> mine(n, 0);
    for (const int v : core) mine[static_cast<std::size_t>(v)] = 1;
    std::vector<double> dist(n, std::numeric_limits<double>::infinity());
    for (const int v : core)
      for (const int w : face_.neighbours[static_cast<std::size_t>(v)])
        if (!mine[static_cast<std::size_t>(w)])
          dist[static_cast<std::size_t>(v)] =
              std::min(dist[static_cast<std::size_t>(v)], (face_.V.row(w) - face_.V.row(v)).norm());
    edgePathDistances(face_, dist, &mine);
    double dmax = 0;
    for (const int v : core)
      if (std::isfinite(dist[static_cast<std::size_t>(v)])) dmax = std::max(dmax, dist[static_cast<std::size_t>(v)]);
    std::vector<double> w;
    w.reserve(core.size());
    for (const int v : core) {
      const double d = dist[static_cast<std::size_t>(v)];
      const double t = (!std::isfinite(d) || dmax <= 0) ? 1.0 : std::clamp(d / dmax, 0.0, 1.0);
      w.push_back(t * t * (3 - 2 * t));
    }
    region_.weights[name] = std::move(w);
  }
  if (region_.transition.empty()) fail("the transition is empty");
  if (failed()) return finish();
  return region_;
}

}  // namespace facebooth::regions::detail
