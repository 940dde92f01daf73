// The shared machinery of every part's selection (private): preset look-ups scaled to the face, landmark checks,
// candidate masks (a box predicate and the facing test), seeded flood fills, the transition ring and the weights.
#pragma once

#include "facebooth/regions/regions.hpp"

#include <Eigen/Core>

#include <array>
#include <functional>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

namespace facebooth::regions::detail {

// A test on one vertex's face-frame position (mm).
using Inside = std::function<bool(const Eigen::Vector3d& p)>;

// Where a core's flood fill starts: the candidate vertex nearest `point` (3D, or in x-y only when `planar`: a point
// given only by its x and y, e.g. the middle of the forehead), which must lie within general.seed_max_mm.
struct Seed {
  Eigen::Vector3d point;
  std::string label;  // named in the unavailable message, e.g. "point 37" or "the forehead's centre"
  bool planar = false;
  // A spare seed may lie beyond general.seed_max_mm of the box's surface (its landmark past the scan's edge) when
  // another seed of the same core is reached: the core grows from those (a note names it). Only for seeds on one
  // piece of surface (the masseter's two jaw points), never for a core with one piece per seed.
  bool spare = false;
};

// y = a x^2 + b x + c through (x_i, y_i), least squares (eq. 3.1's y1). \throw SolverError for < 3 distinct x.
std::array<double, 3> fitParabola(const std::vector<double>& x, const std::vector<double>& y);

// Point-in-polygon in x-y (even-odd rule), optionally grown by `margin` (the Minkowski sum with a disc: inside, or
// within margin of an edge).
bool insidePolygon(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& p, double margin = 0);

class PartBuilder {
 public:
  PartBuilder(std::string part, const FaceContext& face, const Preset& preset);

  const FaceContext& face() const { return face_; }
  double mm(std::string_view key) const;     // preset "<part>.<key>" (mm at the reference face) x face.scale
  double value(std::string_view key) const;  // preset "<part>.<key>" as it is (factors, angles)
  // Marks the part unavailable naming the first point that is missing or below the confidence threshold; false then.
  bool require(std::initializer_list<int> points);
  Eigen::Vector3d P(int index) const { return face_.landmarks.faceMm(index); }
  bool failed() const { return !region_.unavailable.empty(); }
  void fail(const std::string& why);
  void note(const std::string& text) { region_.notes.push_back(text); }

  // Per vertex: true when it lies within `mm` (edge-path length) of the mesh's open boundary (an edge of one
  // triangle: the scan's edge, a hole).
  std::vector<char> nearBoundary(double mm) const;
  // Vertices inside `inside` whose normal lies within `maxFacingDeg` of the face's +z, and not in a core yet.
  std::vector<char> candidates(const Inside& inside, double maxFacingDeg) const;
  // Adds core `name`: the pieces of `mask` connected to the seeds (cores added before are excluded from the mask).
  // `eq` names the inequality system for the unavailable message. False (and the part unavailable) when a seed has
  // no candidate within reach or the core comes out empty.
  bool addCore(const std::string& name, std::vector<char> mask, const std::vector<Seed>& seeds, const std::string& eq);
  // The transition: the pieces of `mask` connected to the cores (minus the cores), then the ring: every vertex
  // within general.ring_mm (or the part's own <part>.ring_mm; edge-path length) or general.ring_min_edges edges of a
  // core. A note says how many core vertices the box alone left next to fixed ones.
  void setTransition(const std::vector<char>& mask, const std::string& eq);
  // Sorted lists, the weights, the final checks. Call once.
  Region finish();

 private:
  int nearestCandidate(const std::vector<char>& mask, const Seed& seed, double* distance) const;
  std::vector<char> floodFill(const std::vector<char>& mask, const std::vector<int>& seeds) const;

  std::string part_;
  const FaceContext& face_;
  const Preset& preset_;
  Region region_;
  std::vector<char> inCore_;  // per vertex: in some core
};

}  // namespace facebooth::regions::detail
