// Joint bundle adjustment of the rig over every board pose (Levenberg–Marquardt, dense normal matrix).
#include "facebooth/calibration/rig_refinement.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"

#include <Eigen/Cholesky>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

namespace facebooth::calib {
namespace {

constexpr int kIntrinsics = 9;  // fx fy cx cy k1 k2 p1 p2 k3
constexpr int kK3 = 8;

// A device as the solver sees it: intrinsics and the rig -> device pose.
struct DeviceState {
  std::array<double, kIntrinsics> in{};
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

// A board pose: x_rig = R·x_board + t.
struct PoseState {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

struct State {
  std::vector<DeviceState> devices;  // 0 = projector, 1 + i = cameras[i]
  std::vector<PoseState> poses;
};

DeviceState toState(const DeviceModel& d) {
  DeviceState s;
  s.in = {d.K(0, 0), d.K(1, 1), d.K(0, 2), d.K(1, 2), d.dist[0], d.dist[1], d.dist[2], d.dist[3], d.dist[4]};
  s.R = d.R;
  s.t = d.t;
  return s;
}

void fromState(DeviceModel& d, const DeviceState& s) {
  d.K << s.in[0], 0.0, s.in[2], 0.0, s.in[1], s.in[3], 0.0, 0.0, 1.0;
  for (int i = 0; i < 5; ++i) d.dist[static_cast<std::size_t>(i)] = s.in[static_cast<std::size_t>(4 + i)];
  d.R = s.R;
  d.t = s.t;
}

Eigen::Matrix3d rotationIncrement(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

// Pixel of a board point; false if it is not in front of the device.
bool projectPoint(const DeviceState& d, const PoseState& p, const cv::Point3f& X, Eigen::Vector2d& px) {
  const Eigen::Vector3d xr = p.R * Eigen::Vector3d(X.x, X.y, X.z) + p.t;
  const Eigen::Vector3d xd = d.R * xr + d.t;
  if (!(xd.z() > 1e-9)) return false;
  const double x = xd.x() / xd.z(), y = xd.y() / xd.z();
  const double r2 = x * x + y * y;
  const auto& k = d.in;
  const double radial = 1.0 + r2 * (k[4] + r2 * (k[5] + r2 * k[8]));
  const double xx = x * radial + 2.0 * k[6] * x * y + k[7] * (r2 + 2.0 * x * x);
  const double yy = y * radial + k[6] * (r2 + 2.0 * y * y) + 2.0 * k[7] * x * y;
  px = Eigen::Vector2d(k[0] * xx + k[2], k[1] * yy + k[3]);
  return true;
}

// Residuals (projected − observed, px) of one observation; false if a point falls behind its device.
bool groupResiduals(const DeviceState& d, const PoseState& p, const BoardObservation& o, double* r) {
  Eigen::Vector2d px;
  for (std::size_t i = 0; i < o.pixels.size(); ++i) {
    if (!projectPoint(d, p, o.boardPoints[i], px)) return false;
    r[2 * i] = px.x() - o.pixels[i].x;
    r[2 * i + 1] = px.y() - o.pixels[i].y;
  }
  return true;
}

// Where each parameter of the state lives in the vector of free parameters (-1: held fixed).
struct Layout {
  std::vector<std::array<int, kIntrinsics>> intrinsics;  // per device
  std::vector<std::array<int, 6>> devicePose;            // per device: rotation increment (3), translation (3)
  std::vector<std::array<int, 6>> boardPose;             // per pose
  int size = 0;
};

Layout makeLayout(std::size_t devices, std::size_t poses, int reference, bool rigFree, const RigRefinementParams& pr) {
  Layout l;
  l.intrinsics.assign(devices, {});
  l.devicePose.assign(devices, {});
  l.boardPose.assign(poses, {});
  for (std::size_t d = 0; d < devices; ++d) {
    for (int k = 0; k < kIntrinsics; ++k) {
      const bool free = rigFree && pr.refineIntrinsics && !(k == kK3 && pr.fixK3);
      l.intrinsics[d][static_cast<std::size_t>(k)] = free ? l.size++ : -1;
    }
    for (int k = 0; k < 6; ++k)
      l.devicePose[d][static_cast<std::size_t>(k)] =
          rigFree && static_cast<int>(d) != reference ? l.size++ : -1;
  }
  for (std::size_t p = 0; p < poses; ++p)
    for (int k = 0; k < 6; ++k) l.boardPose[p][static_cast<std::size_t>(k)] = l.size++;
  return l;
}

// The state moved by a step of the free parameters: intrinsics and translations add, rotations compose on the left.
State applyStep(const State& s, const Layout& l, const Eigen::VectorXd& step) {
  State out = s;
  auto at = [&](int i) { return i >= 0 ? step(i) : 0.0; };
  for (std::size_t d = 0; d < s.devices.size(); ++d) {
    for (int k = 0; k < kIntrinsics; ++k)
      out.devices[d].in[static_cast<std::size_t>(k)] += at(l.intrinsics[d][static_cast<std::size_t>(k)]);
    const auto& ix = l.devicePose[d];
    out.devices[d].R = rotationIncrement({at(ix[0]), at(ix[1]), at(ix[2])}) * s.devices[d].R;
    out.devices[d].t += Eigen::Vector3d(at(ix[3]), at(ix[4]), at(ix[5]));
  }
  for (std::size_t p = 0; p < s.poses.size(); ++p) {
    const auto& ix = l.boardPose[p];
    out.poses[p].R = rotationIncrement({at(ix[0]), at(ix[1]), at(ix[2])}) * s.poses[p].R;
    out.poses[p].t += Eigen::Vector3d(at(ix[3]), at(ix[4]), at(ix[5]));
  }
  return out;
}

int deviceSlot(const BoardObservation& o) { return o.device == kProjectorDevice ? 0 : 1 + o.device; }

// Sum of squared residuals; +inf if a point falls behind its device.
double cost(const State& s, std::span<const BoardObservation> obs) {
  double sum = 0.0;
  std::vector<double> r;
  for (const BoardObservation& o : obs) {
    r.resize(2 * o.pixels.size());
    if (!groupResiduals(s.devices[static_cast<std::size_t>(deviceSlot(o))], s.poses[static_cast<std::size_t>(o.pose)],
                        o, r.data()))
      return std::numeric_limits<double>::infinity();
    for (double v : r) sum += v * v;
  }
  return sum;
}

// The normal equations JᵀJ·δ = −Jᵀr. Each observation depends on one device and one board pose, so its Jacobian
// block has at most 9 + 6 + 6 columns; they are central differences (step ∝ the parameter's scale; truncation error
// ~1e-10 relative, far below the pixel noise).
void normalEquations(const State& s, const Layout& l, std::span<const BoardObservation> obs, Eigen::MatrixXd& JtJ,
                     Eigen::VectorXd& Jtr) {
  JtJ.setZero(l.size, l.size);
  Jtr.setZero(l.size);
  std::vector<double> r0, rp, rm;
  for (const BoardObservation& o : obs) {
    const std::size_t d = static_cast<std::size_t>(deviceSlot(o)), p = static_cast<std::size_t>(o.pose);
    const int n = 2 * static_cast<int>(o.pixels.size());
    r0.resize(static_cast<std::size_t>(n));
    rp.resize(r0.size());
    rm.resize(r0.size());
    groupResiduals(s.devices[d], s.poses[p], o, r0.data());
    // (global index, kind, slot): kind 0 = intrinsic, 1 = device pose, 2 = board pose.
    std::vector<std::array<int, 3>> cols;
    for (int k = 0; k < kIntrinsics; ++k)
      if (const int g = l.intrinsics[d][static_cast<std::size_t>(k)]; g >= 0) cols.push_back({g, 0, k});
    for (int k = 0; k < 6; ++k)
      if (const int g = l.devicePose[d][static_cast<std::size_t>(k)]; g >= 0) cols.push_back({g, 1, k});
    for (int k = 0; k < 6; ++k)
      if (const int g = l.boardPose[p][static_cast<std::size_t>(k)]; g >= 0) cols.push_back({g, 2, k});
    Eigen::MatrixXd J(n, static_cast<int>(cols.size()));
    for (std::size_t c = 0; c < cols.size(); ++c) {
      const auto [g, kind, k] = cols[c];
      DeviceState dp = s.devices[d], dm = s.devices[d];
      PoseState pp = s.poses[p], pm = s.poses[p];
      double h = 0.0;
      if (kind == 0) {
        h = 1e-6 * std::max(1.0, std::abs(dp.in[static_cast<std::size_t>(k)]));
        dp.in[static_cast<std::size_t>(k)] += h;
        dm.in[static_cast<std::size_t>(k)] -= h;
      } else {
        Eigen::Matrix3d& Rp = kind == 1 ? dp.R : pp.R;
        Eigen::Matrix3d& Rm = kind == 1 ? dm.R : pm.R;
        Eigen::Vector3d& tp = kind == 1 ? dp.t : pp.t;
        Eigen::Vector3d& tm = kind == 1 ? dm.t : pm.t;
        if (k < 3) {
          h = 1e-6;
          Eigen::Vector3d w = Eigen::Vector3d::Zero();
          w(k) = h;
          Rp = rotationIncrement(w) * Rp;
          Rm = rotationIncrement(-w) * Rm;
        } else {
          h = 1e-6 * std::max(1.0, tp.norm());
          tp(k - 3) += h;
          tm(k - 3) -= h;
        }
      }
      if (!groupResiduals(dp, pp, o, rp.data()) || !groupResiduals(dm, pm, o, rm.data()))
        throw SolverError("rig refinement: a board point is at its device's focal plane");
      for (int i = 0; i < n; ++i) J(i, static_cast<int>(c)) = (rp[static_cast<std::size_t>(i)] - rm[static_cast<std::size_t>(i)]) / (2.0 * h);
    }
    const Eigen::Map<const Eigen::VectorXd> r(r0.data(), n);
    const Eigen::MatrixXd JtJl = J.transpose() * J;
    const Eigen::VectorXd Jtrl = J.transpose() * r;
    for (std::size_t a = 0; a < cols.size(); ++a) {
      Jtr(cols[a][0]) += Jtrl(static_cast<int>(a));
      for (std::size_t b = 0; b < cols.size(); ++b)
        JtJ(cols[a][0], cols[b][0]) += JtJl(static_cast<int>(a), static_cast<int>(b));
    }
  }
}

// Levenberg–Marquardt with Marquardt's diagonal scaling (the parameters span px, unitless lens terms, radians and
// mm). Returns the iterations taken.
int levenbergMarquardt(State& s, const Layout& l, std::span<const BoardObservation> obs, const RigRefinementParams& pr) {
  double c = cost(s, obs);
  if (!std::isfinite(c)) {
    std::vector<double> r;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      r.resize(2 * obs[i].pixels.size());
      if (!groupResiduals(s.devices[static_cast<std::size_t>(deviceSlot(obs[i]))],
                          s.poses[static_cast<std::size_t>(obs[i].pose)], obs[i], r.data()))
        throw SolverError("rig refinement: the initial rig puts board pose " + std::to_string(obs[i].pose) +
                          " behind device " + std::to_string(obs[i].device) + " (observation " + std::to_string(i) +
                          ")");
    }
  }
  double lambda = 1e-4;
  Eigen::MatrixXd JtJ;
  Eigen::VectorXd Jtr;
  int it = 0;
  for (; it < pr.maxIterations; ++it) {
    normalEquations(s, l, obs, JtJ, Jtr);
    bool accepted = false;
    double next = c;
    while (lambda < 1e16) {
      Eigen::MatrixXd A = JtJ;
      for (int i = 0; i < l.size; ++i) A(i, i) += lambda * std::max(JtJ(i, i), 1e-12);
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(A);
      const Eigen::VectorXd step = ldlt.solve(-Jtr);
      if (ldlt.info() != Eigen::Success || !step.allFinite()) {
        lambda *= 10.0;
        continue;
      }
      State trial = applyStep(s, l, step);
      next = cost(trial, obs);
      if (next < c) {
        s = std::move(trial);
        accepted = true;
        lambda = std::max(lambda * 0.2, 1e-12);
        break;
      }
      lambda *= 10.0;
    }
    if (!accepted) break;  // no step lowers the cost: at the minimum (to machine precision)
    const double gain = (c - next) / std::max(c, 1e-300);
    c = next;
    if (gain < pr.relativeTolerance) {
      ++it;
      break;
    }
  }
  return it;
}

std::string deviceName(const Rig& rig, std::size_t slot) {
  return slot == 0 ? rig.projector.name : rig.cameras[slot - 1].name;
}

void residualStats(const State& s, std::span<const BoardObservation> obs, std::vector<double>& sumSq,
                   std::vector<int>& points) {
  sumSq.assign(s.devices.size(), 0.0);
  points.assign(s.devices.size(), 0);
  std::vector<double> r;
  for (const BoardObservation& o : obs) {
    const std::size_t d = static_cast<std::size_t>(deviceSlot(o));
    r.resize(2 * o.pixels.size());
    groupResiduals(s.devices[d], s.poses[static_cast<std::size_t>(o.pose)], o, r.data());
    for (double v : r) sumSq[d] += v * v;
    points[d] += static_cast<int>(o.pixels.size());
  }
}

}  // namespace

RigRefinement refineRig(const Rig& initial, std::span<const BoardObservation> observations,
                        const RigRefinementParams& params) {
  validate(initial);
  const int cameras = static_cast<int>(initial.cameras.size());
  const int reference = 1 + (cameras == 3 ? kCentreCamera : 0);  // device slot of the rig frame's camera
  int poseCount = 0;
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const BoardObservation& o = observations[i];
    const std::string what = "rig refinement: observation " + std::to_string(i);
    if (o.device != kProjectorDevice && (o.device < 0 || o.device >= cameras))
      throw InvalidInputError(what + ": device " + std::to_string(o.device) + " is neither the projector nor one of " +
                              std::to_string(cameras) + " cameras");
    if (o.pose < 0) throw InvalidInputError(what + ": negative pose index");
    if (o.boardPoints.size() != o.pixels.size())
      throw InvalidInputError(what + ": " + std::to_string(o.boardPoints.size()) + " board points but " +
                              std::to_string(o.pixels.size()) + " pixels");
    if (o.pixels.size() < 4) throw InvalidInputError(what + ": fewer than 4 points");
    for (std::size_t k = 0; k < o.pixels.size(); ++k)
      if (!std::isfinite(o.pixels[k].x) || !std::isfinite(o.pixels[k].y) || !std::isfinite(o.boardPoints[k].x) ||
          !std::isfinite(o.boardPoints[k].y) || !std::isfinite(o.boardPoints[k].z))
        throw InvalidInputError(what + ": a non-finite point");
    poseCount = std::max(poseCount, o.pose + 1);
  }
  if (poseCount == 0) throw InvalidInputError("rig refinement: no observations");

  State s;
  s.devices.push_back(toState(initial.projector));
  for (const DeviceModel& c : initial.cameras) s.devices.push_back(toState(c));
  s.poses.resize(static_cast<std::size_t>(poseCount));
  // Board poses from solvePnP through the initial rig, preferring the reference camera.
  for (int p = 0; p < poseCount; ++p) {
    const BoardObservation* seed = nullptr;
    for (const BoardObservation& o : observations)
      if (o.pose == p && o.device != kProjectorDevice && (!seed || 1 + o.device == reference)) seed = &o;
    if (!seed)
      throw InvalidInputError("rig refinement: no camera observes board pose " + std::to_string(p) +
                              " (poses must be numbered 0..n-1, each seen by a camera)");
    const DeviceModel& cam = initial.cameras[static_cast<std::size_t>(seed->device)];
    cv::Matx33d K;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) K(r, c) = cam.K(r, c);
    const cv::Mat dist(1, 5, CV_64F, const_cast<double*>(cam.dist.data()));
    cv::Vec3d rvec, tvec;
    if (!cv::solvePnP(seed->boardPoints, seed->pixels, K, dist, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE))
      throw SolverError("rig refinement: no initial pose for board pose " + std::to_string(p));
    cv::Matx33d Rb;
    cv::Rodrigues(rvec, Rb);
    Eigen::Matrix3d Rcb;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Rcb(r, c) = Rb(r, c);
    // x_cam = Rcb·x_board + tcb and x_cam = R·x_rig + t  ->  x_rig = Rᵀ(Rcb·x_board + tcb − t).
    s.poses[static_cast<std::size_t>(p)].R = cam.R.transpose() * Rcb;
    s.poses[static_cast<std::size_t>(p)].t = cam.R.transpose() * (Eigen::Vector3d(tvec[0], tvec[1], tvec[2]) - cam.t);
  }

  // "Before": the initial rig held fixed, only the board poses fitted. Then everything together.
  const Layout posesOnly = makeLayout(s.devices.size(), s.poses.size(), reference, false, params);
  levenbergMarquardt(s, posesOnly, observations, params);
  std::vector<double> before, after;
  std::vector<int> points;
  residualStats(s, observations, before, points);
  const Layout joint = makeLayout(s.devices.size(), s.poses.size(), reference, true, params);
  RigRefinement out;
  out.iterations = levenbergMarquardt(s, joint, observations, params);
  residualStats(s, observations, after, points);

  out.rig = initial;
  fromState(out.rig.projector, s.devices[0]);
  for (int c = 0; c < cameras; ++c) fromState(out.rig.cameras[static_cast<std::size_t>(c)], s.devices[1 + c]);
  // The rotations composed from increments drift from orthonormality by ~1e-16 per step; re-orthonormalise.
  auto orthonormal = [](Eigen::Matrix3d& R) {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    R = svd.matrixU() * svd.matrixV().transpose();
  };
  orthonormal(out.rig.projector.R);
  for (DeviceModel& c : out.rig.cameras) orthonormal(c.R);
  bool finite = out.rig.projector.K.allFinite() && out.rig.projector.t.allFinite();
  for (const DeviceModel& c : out.rig.cameras) finite = finite && c.K.allFinite() && c.t.allFinite() && c.R.allFinite();
  if (!finite) throw SolverError("rig refinement: the solve returned a non-finite rig");
  validate(out.rig);

  for (const PoseState& p : s.poses) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = p.R;
    T.translation() = p.t;
    out.boardToRig.push_back(T);
  }
  long total = 0;
  double sb = 0.0, sa = 0.0;
  for (std::size_t d = 0; d < s.devices.size(); ++d) {
    DeviceResidual r;
    r.device = deviceName(initial, d);
    r.points = points[d];
    r.rmsBefore = points[d] > 0 ? std::sqrt(before[d] / points[d]) : 0.0;
    r.rmsAfter = points[d] > 0 ? std::sqrt(after[d] / points[d]) : 0.0;
    out.devices.push_back(r);
    total += points[d];
    sb += before[d];
    sa += after[d];
  }
  out.rmsBefore = std::sqrt(sb / static_cast<double>(total));
  out.rmsAfter = std::sqrt(sa / static_cast<double>(total));
  out.parameters = joint.size;
  out.residuals = static_cast<int>(2 * total);
  auto log = logger("calib");
  log->info("rig refinement: {} parameters, {} residuals, {} iterations: RMS {:.4f} -> {:.4f} px", out.parameters,
            out.residuals, out.iterations, out.rmsBefore, out.rmsAfter);
  return out;
}

}  // namespace facebooth::calib
