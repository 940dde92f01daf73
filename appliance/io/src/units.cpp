#include "facebooth/io/units.hpp"

#include "facebooth/core/error.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

namespace facebooth::io {

double millimetresPer(Units units) {
  switch (units) {
    case Units::Millimetres:
      return 1;
    case Units::Centimetres:
      return 10;
    case Units::Metres:
      return 1000;
    case Units::Inches:
      return 25.4;
    case Units::FormatDefault:
    case Units::Auto:
      break;
  }
  throw InvalidInputError("millimetresPer: FormatDefault and Auto have no fixed factor");
}

UnitGuess guessUnits(const Mesh& mesh) {
  if (mesh.V.rows() == 0) throw InvalidInputError("guessUnits: the mesh has no vertices");
  const Aabb box = bounds(mesh);
  const double height = box.extent().y();
  if (!(height > 0)) throw InvalidInputError("guessUnits: the mesh has zero height (y-extent), cannot judge its size");

  const double yMin = box.max.y() - kHeadTopFraction * height;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    if (mesh.V(i, 1) < yMin) continue;
    lo = lo.cwiseMin(mesh.V.row(i).transpose());
    hi = hi.cwiseMax(mesh.V.row(i).transpose());
  }
  const double size = std::max(hi.x() - lo.x(), hi.z() - lo.z());  // file units
  if (!(size > 0)) throw InvalidInputError("guessUnits: the top of the mesh is a single point or line");

  struct Candidate {
    double factor;
    const char* name;
  };
  static constexpr Candidate kCandidates[] = {
      {1, "millimetres"}, {10, "centimetres"}, {25.4, "inches"}, {1000, "metres"}};
  UnitGuess guess;
  double bestDistance = std::numeric_limits<double>::infinity();
  const char* bestName = nullptr;
  for (const Candidate& c : kCandidates) {
    const double mm = size * c.factor;
    if (mm < kMinHeadSizeMm || mm > kMaxHeadSizeMm) continue;
    const double distance = std::abs(std::log(mm / kTypicalHeadSizeMm));
    if (distance < bestDistance) {
      bestDistance = distance;
      bestName = c.name;
      guess.mmPerUnit = c.factor;
    }
  }
  char buffer[256];
  if (bestName) {
    guess.headSizeMm = size * guess.mmPerUnit;
    std::snprintf(buffer, sizeof buffer, "auto units: treated as %s (x%g): head size %.0f mm", bestName,
                  guess.mmPerUnit, guess.headSizeMm);
  } else {
    guess.standardUnit = false;
    guess.mmPerUnit = kTypicalHeadSizeMm / size;
    guess.headSizeMm = kTypicalHeadSizeMm;
    std::snprintf(buffer, sizeof buffer,
                  "auto units: no standard unit gives a plausible head (%.0f-%.0f mm); scaled by x%.4g so the "
                  "head size is %.0f mm (was %.4g file units)",
                  kMinHeadSizeMm, kMaxHeadSizeMm, guess.mmPerUnit, kTypicalHeadSizeMm, size);
  }
  guess.sentence = buffer;
  return guess;
}

}  // namespace facebooth::io
