// The editing engine (editor.hpp): composition of the active controls, the per-partition field responses, the
// fold check.
#include "facebooth/edit/editor.hpp"

#include "facebooth/core/error.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <set>

namespace facebooth::edit {

struct Editor::FieldSet {
  OperatorFields op;
};

struct Editor::PartitionCache {
  std::string key;
  deform::Partition partition;
  std::vector<std::string> controls;                     // active controls, table order
  std::vector<const FieldSet*> fieldSets;                // aligned with controls
  std::vector<std::vector<int>> coreRows;                // per control: row in partition.core of each op vertex
  std::vector<std::vector<MatX3d>> response;             // per control, per field: band displacement
  // The fold check: the judged faces (not slivers, not tiny) with a vertex in core or band, in local indices into
  // P0 (rows: core, band, then the fixed vertices those faces reach), and their original normals (2·area long).
  struct JudgedFace {
    int face;
    std::array<int, 3> local;
    Eigen::Vector3d n0;
  };
  std::vector<JudgedFace> judged;
  MatX3d P0;
};

namespace {

constexpr std::size_t kPartitionCacheSize = 4;
constexpr double kMinAreaRatio = 0.05;  // a triangle shrunk below 5 % of its area counts as collapsed
constexpr double kSliverQuality = 0.05;  // 2·area / longest edge²: 0.87 equilateral, 0.05 a 1:35 needle
constexpr double kTinyArea = 0.02;       // faces below 2 % of the edited area's median face area: too small to judge

std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::vector<int> sortedUnion(std::vector<int> a, const std::vector<int>& b) {
  a.insert(a.end(), b.begin(), b.end());
  std::sort(a.begin(), a.end());
  a.erase(std::unique(a.begin(), a.end()), a.end());
  return a;
}

std::vector<int> sortedDifference(const std::vector<int>& a, const std::vector<int>& b) {
  std::vector<int> out;
  std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

}  // namespace

regions::GeometrySliders geometrySliders(const ControlSpec& spec, const EditState& state) {
  regions::GeometrySliders g;
  for (const SliderSpec& s : spec.sliders)
    if (s.geometry) g[s.name] = state.value(spec.name, s.name);
  if (spec.name == "eyes") {
    // Eq. 3.2 widens the transition with p; the widest one (the slider's range end) is used for every p, so that
    // dragging never changes the partition (small edits decay inside it just the same).
    const SliderSpec& size = spec.slider("size");
    g["size"] = std::max(std::abs(size.min), std::abs(size.max)) + 1.0;  // + the per-side slider's reach
  }
  return g;
}

deform::DeformParams defaultDeformParams() {
  deform::DeformParams p;
  p.order = 3;
  // A 10 mm foundation, so that no stretch of a band along the scan's border carries the push far on (fran360's and
  // Lee's double chins, whose bands run into the neck, moved 0.20 and 0.07 ml; the other 34 control-scan pairs at
  // most 0.014 ml; appliance/deform README "Foundation").
  p.foundationMm = 10.0;
  return p;
}

Editor::Editor(const Mesh& original, const landmarks::LandmarkSet& landmarks, const regions::Preset& preset,
               deform::DeformParams params)
    : original_(original), preset_(preset) {
  face_ = regions::makeFaceContext(original_, landmarks, preset_);
  deformer_ = std::make_unique<deform::Deformer>(original_, params);
}

Editor::~Editor() = default;

std::string Editor::geometryKey(const std::string& controlName, const EditState& state) const {
  const ControlSpec& spec = control(controlName);
  std::string key = spec.part;
  for (const auto& [name, value] : geometrySliders(spec, state)) key += "|" + name + "=" + number(value);
  return key;
}

const regions::Region& Editor::region(const std::string& controlName, const EditState& state) {
  const ControlSpec& spec = control(controlName);
  const std::string key = geometryKey(controlName, state);
  auto it = regions_.find(key);
  if (it == regions_.end())
    it = regions_.emplace(key, regions::selectRegion(spec.part, face_, preset_, geometrySliders(spec, state))).first;
  return it->second;
}

const Editor::FieldSet& Editor::fields(const std::string& controlName, const EditState& state) {
  const std::string key = controlName + "@" + geometryKey(controlName, state);
  auto it = fields_.find(key);
  if (it != fields_.end()) return *it->second;
  const regions::Region& r = region(controlName, state);
  if (!r.available()) throw EditError(controlName + " is not available on this scan: " + r.unavailable);
  auto set = std::make_unique<FieldSet>();
  try {
    set->op = operatorFields(control(controlName), face_, r);
  } catch (const EditError&) {
    throw;
  } catch (const InvalidInputError& e) {
    throw EditError(controlName + " is not available on this scan: " + e.what());
  }
  return *fields_.emplace(key, std::move(set)).first->second;
}

std::vector<ControlStatus> Editor::status() {
  std::vector<ControlStatus> out;
  const EditState defaults = resolve({});
  for (const ControlSpec& spec : controls()) {
    ControlStatus s{spec.name, true, ""};
    try {
      fields(spec.name, defaults);
    } catch (const InvalidInputError& e) {
      s.available = false;
      s.reason = e.what();
    }
    out.push_back(std::move(s));
  }
  return out;
}

EditOutcome Editor::apply(const EditList& edits) { return apply(resolve(edits)); }

namespace {

// The active controls of a state (table order) and the key of their partition.
std::vector<std::string> activeControls(const EditState& state) {
  std::vector<std::string> active;
  for (const ControlSpec& spec : controls())
    if (state.active(spec.name)) active.push_back(spec.name);
  return active;
}

}  // namespace

Editor::PartitionCache& Editor::partitionFor(const EditState& state, const std::vector<std::string>& active,
                                             double& factorMs) {
  std::string key;
  for (const std::string& c : active) key += c + "@" + geometryKey(c, state) + ";";
  auto found = std::find_if(partitions_.begin(), partitions_.end(), [&](const auto& p) { return p->key == key; });
  if (found != partitions_.end()) {
    std::rotate(partitions_.begin(), found, found + 1);
    return *partitions_.front();
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto pc = std::make_unique<PartitionCache>();
  pc->key = key;
  std::vector<int> core, transition;
  for (const std::string& c : active) {
    const FieldSet& fs = fields(c, state);
    pc->controls.push_back(c);
    pc->fieldSets.push_back(&fs);
    core = sortedUnion(std::move(core), fs.op.vertices);
    transition = sortedUnion(std::move(transition), region(c, state).transition);
  }
  pc->partition.core = core;
  pc->partition.band = sortedDifference(transition, core);
  deformer_->setPartition(pc->partition);
  const auto rowIn = [&](int v) {
    return static_cast<int>(std::lower_bound(core.begin(), core.end(), v) - core.begin());
  };
  for (const FieldSet* fs : pc->fieldSets) {
    std::vector<int> rows;
    rows.reserve(fs->op.vertices.size());
    for (int v : fs->op.vertices) rows.push_back(rowIn(v));
    std::vector<MatX3d> responses;
    for (const MatX3d& field : fs->op.fields) {
      MatX3d full = MatX3d::Zero(static_cast<Eigen::Index>(core.size()), 3);
      for (std::size_t i = 0; i < rows.size(); ++i) full.row(rows[i]) = field.row(static_cast<Eigen::Index>(i));
      responses.push_back(deformer_->solveBand(full));
    }
    pc->coreRows.push_back(std::move(rows));
    pc->response.push_back(std::move(responses));
  }

  // The fold check's faces, prepared once: every face with a vertex in the core or band, in local indices (the
  // partition's rows, core then band, then the fixed vertices those faces reach), with its original normal.
  const std::size_t nc = pc->partition.core.size(), nb = pc->partition.band.size();
  std::vector<int> local(static_cast<std::size_t>(original_.vertexCount()), -1);
  for (std::size_t i = 0; i < nc; ++i) local[static_cast<std::size_t>(pc->partition.core[i])] = static_cast<int>(i);
  for (std::size_t i = 0; i < nb; ++i)
    local[static_cast<std::size_t>(pc->partition.band[i])] = static_cast<int>(nc + i);
  std::vector<int> extended;  // local index - nc - nb -> vertex, for the fixed ones
  std::vector<int> faces;
  for (Eigen::Index f = 0; f < original_.faceCount(); ++f) {
    const int a = original_.F(f, 0), b = original_.F(f, 1), c = original_.F(f, 2);
    if (local[static_cast<std::size_t>(a)] < 0 && local[static_cast<std::size_t>(b)] < 0 &&
        local[static_cast<std::size_t>(c)] < 0)
      continue;
    faces.push_back(static_cast<int>(f));
  }
  std::vector<double> a2(faces.size());
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const int f = faces[i];
    const auto a = original_.V.row(original_.F(f, 0)), b = original_.V.row(original_.F(f, 1)),
               c = original_.V.row(original_.F(f, 2));
    a2[i] = (b - a).transpose().cross((c - a).transpose()).norm();
  }
  double minJudgedArea2 = 0;
  if (!a2.empty()) {
    std::vector<double> sorted = a2;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    minJudgedArea2 = kTinyArea * sorted[sorted.size() / 2];
  }
  // Slivers of the scan itself (2·area below kSliverQuality of the longest edge squared: marching-cubes needles and
  // caps, a tenth of a reconstructed face's triangles) have no well-defined normal — a displacement difference of a
  // micrometre across them turns it — so they are not judged by their normal; they are judged with their
  // neighbours, whose normals they share. The same holds for faces far smaller than their neighbours (below
  // kTinyArea of the median: the corner chips of a marching-cubes cell, whose three vertices move by the same amount
  // to a micrometre).
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const int f = faces[i];
    const auto a0 = original_.V.row(original_.F(f, 0)), b0 = original_.V.row(original_.F(f, 1)),
               c0 = original_.V.row(original_.F(f, 2));
    const double longest2 = std::max({(b0 - a0).squaredNorm(), (c0 - b0).squaredNorm(), (a0 - c0).squaredNorm()});
    if (!(a2[i] > kSliverQuality * longest2) || !(a2[i] > minJudgedArea2)) continue;
    std::array<int, 3> tri{};
    for (int k = 0; k < 3; ++k) {
      const int v = original_.F(f, k);
      int& l = local[static_cast<std::size_t>(v)];
      if (l < 0) {
        l = static_cast<int>(nc + nb + extended.size());
        extended.push_back(v);
      }
      tri[static_cast<std::size_t>(k)] = l;
    }
    pc->judged.push_back({f, tri, (b0 - a0).transpose().cross((c0 - a0).transpose())});
  }
  pc->P0.resize(static_cast<Eigen::Index>(nc + nb + extended.size()), 3);
  for (std::size_t i = 0; i < nc; ++i) pc->P0.row(static_cast<Eigen::Index>(i)) = original_.V.row(pc->partition.core[i]);
  for (std::size_t i = 0; i < nb; ++i)
    pc->P0.row(static_cast<Eigen::Index>(nc + i)) = original_.V.row(pc->partition.band[i]);
  for (std::size_t i = 0; i < extended.size(); ++i)
    pc->P0.row(static_cast<Eigen::Index>(nc + nb + i)) = original_.V.row(extended[i]);

  factorMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  partitions_.insert(partitions_.begin(), std::move(pc));
  if (partitions_.size() > kPartitionCacheSize) partitions_.pop_back();
  return *partitions_.front();
}

MatX3d Editor::displacements(const PartitionCache& cache, const EditState& state) const {
  // Recombine the fields and their responses with the sliders' coefficients (table order).
  const Eigen::Index nc = static_cast<Eigen::Index>(cache.partition.core.size());
  const Eigen::Index nb = static_cast<Eigen::Index>(cache.partition.band.size());
  MatX3d D = MatX3d::Zero(nc + nb, 3);
  for (std::size_t c = 0; c < cache.controls.size(); ++c) {
    const std::vector<double> coeff = operatorCoefficients(control(cache.controls[c]), state);
    const OperatorFields& op = cache.fieldSets[c]->op;
    const std::vector<int>& rows = cache.coreRows[c];
    for (std::size_t k = 0; k < coeff.size(); ++k) {
      if (coeff[k] == 0.0) continue;
      const MatX3d& field = op.fields[k];
      for (std::size_t i = 0; i < rows.size(); ++i) D.row(rows[i]) += coeff[k] * field.row(static_cast<Eigen::Index>(i));
      D.bottomRows(nb).noalias() += coeff[k] * cache.response[c][k];
    }
  }
  return D;
}

int Editor::countFolds(const PartitionCache& cache, const MatX3d& D, int* first) const {
  // No judged triangle of the edited area may flip or collapse (partitionFor says which are judged).
  const Eigen::Index moved = D.rows();
  const auto position = [&](int l) -> Eigen::Vector3d {
    if (l < moved) return (cache.P0.row(l) + D.row(l)).transpose();
    return cache.P0.row(l).transpose();
  };
  int folded = 0;
  for (const PartitionCache::JudgedFace& j : cache.judged) {
    const Eigen::Vector3d a1 = position(j.local[0]), b1 = position(j.local[1]), c1 = position(j.local[2]);
    const Eigen::Vector3d n1 = (b1 - a1).cross(c1 - a1);
    if (j.n0.dot(n1) <= 0 || n1.norm() < kMinAreaRatio * j.n0.norm()) {
      if (folded++ == 0 && first) *first = j.face;
    }
  }
  return folded;
}

void Editor::checkFolds(const PartitionCache& cache, const MatX3d& D, const EditState& state,
                        const std::vector<std::string>& active) const {
  int firstFolded = -1;
  const int folded = countFolds(cache, D, &firstFolded);
  if (folded == 0) return;
  // The largest fraction s of the edit (every active displacement slider at s times its value) that folds nothing,
  // on the same partition: the steps s = k/16 up from 0 until one folds, then halving that step 6 times. A step may
  // pass a fraction that folds between two that do not (folding need not be monotone in s), but every fraction
  // answered has itself been checked.
  const auto scaled = [&](double s) {
    EditState t = state;
    for (const std::string& c : active)
      for (const SliderSpec& sl : control(c).sliders)
        if (!sl.geometry) {
          double& v = t.values[c][sl.name];
          v = sl.defaultValue + s * (v - sl.defaultValue);
        }
    return t;
  };
  const auto folds = [&](double s) { return countFolds(cache, displacements(cache, scaled(s))) > 0; };
  constexpr int kSteps = 16, kHalvings = 6;
  double good = 0, bad = 1;
  for (int k = 1; k < kSteps; ++k) {
    const double s = static_cast<double>(k) / kSteps;
    if (folds(s)) {
      bad = s;
      break;
    }
    good = s;
  }
  for (int h = 0; h < kHalvings; ++h) {
    const double mid = 0.5 * (good + bad);
    (folds(mid) ? bad : good) = mid;
  }
  std::string what;
  for (const std::string& c : active) what += (what.empty() ? "" : ", ") + c;
  std::string message = "the edit (" + what + ") would fold the mesh: " + std::to_string(folded) +
                        " triangle(s) flip or collapse (first: face " + std::to_string(firstFolded) +
                        "); reduce the slider values";
  EditList foldFree;
  if (good > 0) {
    const EditState t = scaled(good);
    std::string list;
    for (const std::string& c : active)
      for (const SliderSpec& sl : control(c).sliders)
        if (!sl.geometry && state.value(c, sl.name) != sl.defaultValue) {
          const double v = t.value(c, sl.name);
          foldFree.push_back({c, sl.name, v});
          // Printed towards the identity at 0.01 of the unit: the printed value folds nothing either.
          const double shown = sl.defaultValue + std::trunc(100.0 * (v - sl.defaultValue)) / 100.0;
          list += (list.empty() ? "" : ", ") + formatSetting({c, sl.name, shown}) + " " + sl.unit;
        }
    char pct[16];
    std::snprintf(pct, sizeof pct, "%.0f", std::floor(100.0 * good));
    message += ": nothing folds up to " + std::string(pct) + " % of them (" + list + ")";
  }
  throw EditError(message, good, std::move(foldFree));
}

EditOutcome Editor::apply(const EditState& state) {
  EditOutcome out;
  out.clamped = state.clamped;
  out.active = activeControls(state);
  out.V = original_.V;
  if (out.active.empty()) return out;
  const PartitionCache& cache = partitionFor(state, out.active, out.factorMs);
  const MatX3d D = displacements(cache, state);
  checkFolds(cache, D, state, out.active);
  const deform::Partition& part = cache.partition;
  const std::size_t nc = part.core.size();
  for (std::size_t i = 0; i < nc; ++i) out.V.row(part.core[i]) += D.row(static_cast<Eigen::Index>(i));
  for (std::size_t i = 0; i < part.band.size(); ++i)
    out.V.row(part.band[i]) += D.row(static_cast<Eigen::Index>(nc + i));
  out.core = part.core;
  out.band = part.band;
  return out;
}

EditTick Editor::tick(const EditList& edits) { return tick(resolve(edits)); }

EditTick Editor::tick(const EditState& state) {
  EditTick out;
  out.clamped = state.clamped;
  out.active = activeControls(state);
  if (live_.rows() != original_.V.rows()) live_ = original_.V;
  const auto resetLive = [&] {
    for (int v : liveRows_) live_.row(v) = original_.V.row(v);
    liveRows_.clear();
    liveKey_.clear();
  };
  if (out.active.empty()) {
    out.partitionChanged = !liveKey_.empty();
    resetLive();
    return out;
  }
  const PartitionCache& cache = partitionFor(state, out.active, out.factorMs);
  const MatX3d D = displacements(cache, state);
  checkFolds(cache, D, state, out.active);  // throws before live_ is touched
  const deform::Partition& part = cache.partition;
  if (liveKey_ != cache.key) {
    out.partitionChanged = !liveKey_.empty();
    resetLive();
    liveRows_ = part.core;
    liveRows_.insert(liveRows_.end(), part.band.begin(), part.band.end());
    liveKey_ = cache.key;
  }
  // The same sums as apply(): original + displacement, row by row.
  for (std::size_t i = 0; i < liveRows_.size(); ++i)
    live_.row(liveRows_[i]) = original_.V.row(liveRows_[i]) + D.row(static_cast<Eigen::Index>(i));
  out.coreCount = part.core.size();
  out.bandCount = part.band.size();
  return out;
}

Mesh Editor::editedMesh(const EditOutcome& outcome) const {
  if (outcome.V.rows() != original_.V.rows())
    throw InvalidInputError("editedMesh: the outcome has " + std::to_string(outcome.V.rows()) +
                            " vertices, the scan " + std::to_string(original_.V.rows()));
  Mesh m = original_;
  m.V = outcome.V;
  if (m.hasNormals()) m.N = vertexNormals(m);
  return m;
}

}  // namespace facebooth::edit
