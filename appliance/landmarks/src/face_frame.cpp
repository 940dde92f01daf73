// The face frame fit: mid-sagittal plane from the mirrored iBUG pairs, up from the nose line, origin at the nasion.
#include "facebooth/landmarks/face_frame.hpp"

#include "facebooth/core/error.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <cmath>
#include <string>
#include <utility>

namespace facebooth::landmarks {
namespace {

// Mirrored pairs of the iBUG markup used by the plane fit, (subject's right, subject's left). The jaw contour is
// left out: in 2D it is a silhouette, so its two sides are not anatomical mirror images once the head turns.
constexpr std::pair<int, int> kFramePairs[] = {
    {17, 26}, {18, 25}, {19, 24}, {20, 23}, {21, 22},            // brows
    {31, 35}, {32, 34},                                          // nose base
    {36, 45}, {37, 44}, {38, 43}, {39, 42}, {40, 47}, {41, 46},  // eyes
    {48, 54}, {49, 53}, {50, 52}, {59, 55}, {58, 56},            // outer lips
    {60, 64}, {61, 63}, {67, 65},                                // inner lips
};
constexpr int kFrameMidline[] = {27, 28, 29, 30, 33, 51, 57, 62, 66};

struct Plane {
  Eigen::Vector3d n;  // unit, from the subject's right to left
  double c;           // n·p = c on the plane
};

// The weighted plane fit of fitFaceFrame's header, over the pairs/midline points with use* set.
bool fitPlane(const LandmarkSet& set, const std::vector<bool>& usePair, const std::vector<bool>& useMid, Plane& plane) {
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int pairs = 0;
  for (std::size_t k = 0; k < std::size(kFramePairs); ++k) {
    if (!usePair[k]) continue;
    const Landmark& r = set[kFramePairs[k].first];
    const Landmark& l = set[kFramePairs[k].second];
    const double w = std::min(r.confidence, l.confidence);
    const Eigen::Vector3d d = l.rigMm - r.rigMm;
    scatter += w * d * d.transpose();
    sum += w * d;
    ++pairs;
  }
  if (pairs < 4) return false;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  Eigen::Vector3d n = eig.eigenvectors().col(2);
  if (!(eig.eigenvalues()(2) > 1e-9) || !n.allFinite()) return false;
  if (n.dot(sum) < 0) n = -n;
  double wc = 0, wsum = 0;
  for (std::size_t k = 0; k < std::size(kFramePairs); ++k) {
    if (!usePair[k]) continue;
    const Landmark& r = set[kFramePairs[k].first];
    const Landmark& l = set[kFramePairs[k].second];
    const double w = std::min(r.confidence, l.confidence);
    wc += w * n.dot(0.5 * (l.rigMm + r.rigMm));
    wsum += w;
  }
  for (std::size_t k = 0; k < std::size(kFrameMidline); ++k) {
    if (!useMid[k]) continue;
    const Landmark& m = set[kFrameMidline[k]];
    wc += m.confidence * n.dot(m.rigMm);
    wsum += m.confidence;
  }
  plane = {n, wc / wsum};
  return true;
}

bool usable(const LandmarkSet& set, int i) { return set[i].usable() && set[i].rigMm.allFinite(); }

}  // namespace

int mirrorIndex(int index) {
  (void)pointInfo(index);  // range check
  if (index <= 16) return 16 - index;
  if (index <= 26) return 43 - index;
  if (index <= 30) return index;
  if (index <= 35) return 66 - index;
  if (index <= 47) {
    constexpr int kEye[] = {45, 44, 43, 42, 47, 46, 39, 38, 37, 36, 41, 40};
    return kEye[index - 36];
  }
  if (index <= 59) {
    constexpr int kOuter[] = {54, 53, 52, 51, 50, 49, 48, 59, 58, 57, 56, 55};
    return kOuter[index - 48];
  }
  if (index <= 67) {
    constexpr int kInner[] = {64, 63, 62, 61, 60, 67, 66, 65};
    return kInner[index - 60];
  }
  switch (index) {
    case pt::kHairlineRight:
      return pt::kHairlineLeft;
    case pt::kHairlineLeft:
      return pt::kHairlineRight;
    case pt::kEarlobeRight:
      return pt::kEarlobeLeft;
    case pt::kEarlobeLeft:
      return pt::kEarlobeRight;
    case pt::kMalarRight:
      return pt::kMalarLeft;
    case pt::kMalarLeft:
      return pt::kMalarRight;
    default:
      return index;  // hairline centre, submental
  }
}

bool faceFrameDependsOn(int index) { return index >= 17 && index < kDetectedCount; }

FaceFrame fitFaceFrame(const LandmarkSet& set, const FaceFrameParams& params, FaceFrameReport* report) {
  std::vector<bool> usePair(std::size(kFramePairs)), useMid(std::size(kFrameMidline));
  for (std::size_t k = 0; k < usePair.size(); ++k) {
    usePair[k] = usable(set, kFramePairs[k].first) && usable(set, kFramePairs[k].second);
  }
  for (std::size_t k = 0; k < useMid.size(); ++k) useMid[k] = usable(set, kFrameMidline[k]);

  Plane plane;
  if (!fitPlane(set, usePair, useMid, plane)) {
    throw InvalidInputError("face frame: fewer than 4 usable mirrored landmark pairs (or all pairs coincide)");
  }
  // One robust refit without the pairs (and midline points) farther than pairOutlierMm from the plane.
  std::vector<int> dropped;
  std::vector<bool> refitPair = usePair, refitMid = useMid;
  for (std::size_t k = 0; k < usePair.size(); ++k) {
    if (!usePair[k]) continue;
    const Eigen::Vector3d mid = 0.5 * (set[kFramePairs[k].first].rigMm + set[kFramePairs[k].second].rigMm);
    if (std::abs(plane.n.dot(mid) - plane.c) > params.pairOutlierMm) {
      refitPair[k] = false;
      dropped.push_back(kFramePairs[k].first);
    }
  }
  for (std::size_t k = 0; k < useMid.size(); ++k) {
    if (useMid[k] && std::abs(plane.n.dot(set[kFrameMidline[k]].rigMm) - plane.c) > params.pairOutlierMm) {
      refitMid[k] = false;
    }
  }
  if (refitPair != usePair || refitMid != useMid) {
    Plane refit;
    if (fitPlane(set, refitPair, refitMid, refit)) {
      plane = refit;
      usePair = refitPair;
      useMid = refitMid;
    } else {
      dropped.clear();
    }
  }

  const Eigen::Vector3d x = plane.n;
  Eigen::Vector3d up;
  std::string upFrom;
  auto mean = [&](std::initializer_list<int> ids, Eigen::Vector3d& out) {
    out.setZero();
    for (int i : ids) {
      if (!usable(set, i)) return false;
      out += set[i].rigMm;
    }
    out /= static_cast<double>(ids.size());
    return true;
  };
  Eigen::Vector3d eyes, mouth;
  if (usable(set, pt::kNasion) && usable(set, pt::kSubnasale)) {
    up = set[pt::kNasion].rigMm - set[pt::kSubnasale].rigMm;
    upFrom = "nasion-subnasale";
  } else if (mean({36, 39, 42, 45}, eyes) && mean({48, 54}, mouth)) {
    up = eyes - mouth;
    upFrom = "eyes-mouth";
  } else {
    throw InvalidInputError("face frame: neither nasion+subnasale nor the eye and mouth corners are usable");
  }
  up -= up.dot(x) * x;
  if (!(up.norm() > 1e-6)) throw InvalidInputError("face frame: the up direction is parallel to the midline normal");
  const Eigen::Vector3d y = up.normalized();
  const Eigen::Vector3d z = x.cross(y);

  Eigen::Vector3d originPoint;
  if (usable(set, pt::kNasion)) {
    originPoint = set[pt::kNasion].rigMm;
  } else if (!mean({39, 42}, originPoint)) {
    throw InvalidInputError("face frame: neither the nasion nor the inner eye corners are usable for the origin");
  }
  const Eigen::Vector3d origin = originPoint - (x.dot(originPoint) - plane.c) * x;

  FaceFrame frame;
  frame.R.row(0) = x.transpose();
  frame.R.row(1) = y.transpose();
  frame.R.row(2) = z.transpose();
  frame.t = -frame.R * origin;

  if (report) {
    *report = FaceFrameReport{};
    double planeSq = 0, mirrorSq = 0;
    int planeN = 0;
    for (std::size_t k = 0; k < usePair.size(); ++k) {
      if (!usePair[k]) continue;
      const Eigen::Vector3d& r = set[kFramePairs[k].first].rigMm;
      const Eigen::Vector3d& l = set[kFramePairs[k].second].rigMm;
      const double e = x.dot(0.5 * (r + l)) - plane.c;
      planeSq += e * e;
      ++planeN;
      const Eigen::Vector3d mirrored = r - 2.0 * (x.dot(r) - plane.c) * x;
      mirrorSq += (mirrored - l).squaredNorm();
      ++report->pairsUsed;
    }
    for (std::size_t k = 0; k < useMid.size(); ++k) {
      if (!useMid[k]) continue;
      const double e = x.dot(set[kFrameMidline[k]].rigMm) - plane.c;
      planeSq += e * e;
      ++planeN;
      ++report->midlineUsed;
    }
    report->planeRmsMm = std::sqrt(planeSq / std::max(planeN, 1));
    report->mirrorRmsMm = std::sqrt(mirrorSq / std::max(report->pairsUsed, 1));
    report->droppedPairs = dropped;
    report->upFrom = upFrom;
  }
  return frame;
}

void refitFaceFrame(LandmarkSet& set, const FaceFrameParams& params) {
  set.frame = fitFaceFrame(set, params);
  set.hasFrame = true;
}

}  // namespace facebooth::landmarks
