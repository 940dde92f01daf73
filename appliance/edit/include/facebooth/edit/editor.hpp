// The editing engine: the original scan + an edit list -> the edited vertex positions.
//
// Composition (any number of controls, any order, one solve): every active control contributes its operator's core
// displacement (operators.hpp), computed on the ORIGINAL scan, so no control depends on another. The partition of
// the solve is core = the union of the active controls' cores (a vertex in two cores moves by the sum of both),
// band = the union of their transitions minus that core, everything else fixed. One Laplacian solve (deform/)
// carries the band. Because the solve is linear and every operator is a fixed combination of a few fields,
// the band response of each field is solved once per partition and a slider tick only recombines them:
// exact, a few multiply-adds per band vertex. The sum runs in the control table's order, never the list's, so
// the result does not depend on the order of the edits. A control whose sliders are all at their defaults takes no
// part; with no active control the original positions are returned bit for bit.
#pragma once

#include "facebooth/core/error.hpp"
#include "facebooth/core/mesh.hpp"
#include "facebooth/deform/deformer.hpp"
#include "facebooth/edit/edit_list.hpp"
#include "facebooth/edit/operators.hpp"
#include "facebooth/landmarks/landmark_set.hpp"
#include "facebooth/regions/preset.hpp"
#include "facebooth/regions/regions.hpp"

#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace facebooth::edit {

// An edit that cannot be applied: a control not available on this scan, or a result that would fold the mesh.
// The mesh is never changed when it is thrown.
class EditError : public InvalidInputError {
 public:
  using InvalidInputError::InvalidInputError;
  // For a fold: the same edit scaled towards the identity as far as it folds nothing (every active displacement
  // slider at foldFreeFraction of its value, geometry sliders unchanged), found by Editor on the refused edit's own
  // partition, to 1/1024 of the edit; what a slider drag can stop at. Empty (fraction 0) for the other refusals, and
  // when no fraction down to 1/1024 is fold-free.
  EditError(const std::string& message, double foldFreeFraction, EditList foldFree)
      : InvalidInputError(message), foldFreeFraction_(foldFreeFraction), foldFree_(std::move(foldFree)) {}
  double foldFreeFraction() const { return foldFreeFraction_; }
  const EditList& foldFree() const { return foldFree_; }

 private:
  double foldFreeFraction_ = 0;
  EditList foldFree_;
};

struct ControlStatus {
  std::string control;
  bool available = false;
  std::string reason;  // why not (a missing landmark, an empty region)
};

struct EditOutcome {
  MatX3d V;                          // edited positions (rig frame, same rows as the original)
  std::vector<std::string> active;   // the controls that took part
  std::vector<std::string> clamped;  // slider values that were clamped to their range
  std::vector<int> core;             // the partition of the solve (sorted vertex lists)
  std::vector<int> band;
  double factorMs = 0;               // time spent (re)factoring for this call (0 when the partition was cached)
};

// What a slider tick (Editor::tick) did; the positions are the editor's live ones (Editor::livePositions()).
struct EditTick {
  std::vector<std::string> active;
  std::vector<std::string> clamped;
  std::size_t coreCount = 0;  // the partition's sizes
  std::size_t bandCount = 0;
  bool partitionChanged = false;  // the live rows of another partition were reset first
  double factorMs = 0;
};

// The deformation the editor uses by default: triharmonic (order 3, C2 at both borders of the band; the issue asks for
// bi-Laplacian or better). At a third of each slider's range on the five shared scans, 12 of 115 slider-scan pairs
// were over the 5-degree seam target instead of 17 with the bi-Laplacian, the worst 8.4 instead of 9.2 degrees (README
// "Measured"); a partition change costs 1.3-1.6x as much, a tick the same (the response basis).
deform::DeformParams defaultDeformParams();

class Editor {
 public:
  // Prepares the face (regions::makeFaceContext; the mesh is copied). \throw InvalidInputError when the landmarks
  // have no face frame or no usable eyes (no control can work without the face's scale).
  Editor(const Mesh& original, const landmarks::LandmarkSet& landmarks,
         const regions::Preset& preset = regions::defaultPreset(),
         deform::DeformParams params = defaultDeformParams());
  ~Editor();
  Editor(const Editor&) = delete;
  Editor& operator=(const Editor&) = delete;

  const Mesh& original() const { return original_; }
  const regions::FaceContext& face() const { return face_; }
  const regions::Preset& preset() const { return preset_; }

  // Availability of every control on this scan (the region selection with the default geometry sliders).
  std::vector<ControlStatus> status();

  // The region of `control` for the slider values of `state` (geometry sliders such as apple_cheeks.radius).
  const regions::Region& region(const std::string& control, const EditState& state);

  // Applies the list. \throw InvalidInputError for unknown names (resolve()), EditError when an active control is
  // not available or the result folds a triangle (flips it or collapses it); the editor stays usable.
  EditOutcome apply(const EditList& edits);
  // The same for an already resolved state.
  EditOutcome apply(const EditState& state);

  // The interactive path (a slider drag): the same positions as apply(state).V, bit for bit, but kept in the
  // editor's live positions and updated in place: only the rows of the new partition are written (and, when the
  // partition changed, the previous partition's rows are first reset to the original). No copy of the whole mesh,
  // so a tick on an unchanged partition costs the recombination, the fold check and the written rows.
  // \throw as apply(); on a throw the live positions are unchanged.
  EditTick tick(const EditList& edits);
  EditTick tick(const EditState& state);
  // The live positions: the original's until the first tick, then the last successful tick's.
  const MatX3d& livePositions() const { return live_; }

  // The original mesh with the edited positions (normals recomputed when the original had them).
  Mesh editedMesh(const EditOutcome& outcome) const;

 private:
  struct FieldSet;
  struct PartitionCache;
  const FieldSet& fields(const std::string& control, const EditState& state);
  // The cached partition for the active controls of `state` (built and factored when new; factorMs set then).
  PartitionCache& partitionFor(const EditState& state, const std::vector<std::string>& active, double& factorMs);
  // The displacements of the partition's rows for `state`: core rows first, then band rows (table order sums).
  MatX3d displacements(const PartitionCache& cache, const EditState& state) const;
  // The judged triangles that D flips or collapses (the first one's face in *first).
  int countFolds(const PartitionCache& cache, const MatX3d& D, int* first = nullptr) const;
  // \throw EditError when the displaced partition folds a judged triangle, with the fold-free scaled edit.
  void checkFolds(const PartitionCache& cache, const MatX3d& D, const EditState& state,
                  const std::vector<std::string>& active) const;
  std::string geometryKey(const std::string& control, const EditState& state) const;

  Mesh original_;
  regions::Preset preset_;
  regions::FaceContext face_;
  std::unique_ptr<deform::Deformer> deformer_;
  std::map<std::string, regions::Region> regions_;          // by geometry key
  std::map<std::string, std::unique_ptr<FieldSet>> fields_;  // by geometry key
  std::vector<std::unique_ptr<PartitionCache>> partitions_;  // most recent first (a few)
  MatX3d live_;                  // tick(): the live positions
  std::string liveKey_;          // the partition whose rows live_ holds edited ("" = none)
  std::vector<int> liveRows_;    // those rows (core then band)
};

// regions::GeometrySliders of a control for a state: the geometry sliders' values, and for the eyes the widest
// transition of eq. 3.2 (the size slider's range end), so that the partition does not change while dragging.
regions::GeometrySliders geometrySliders(const ControlSpec& spec, const EditState& state);

}  // namespace facebooth::edit
