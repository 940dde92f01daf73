// The paper's region operators (section 3) as displacement fields of the core vertices.
//
// Every operator is written as d(core) = sum_k c_k(sliders) * U_k with a few FIXED fields U_k (one per operator
// degree of freedom) and scalar coefficients c_k: normal pushes and translations are linear in their slider, the
// parabola refits of eq. 3.3 are linear in the moved points, and a rotation by t about an axis is exactly
// I + sin(t) K + (1 - cos t) K^2 (Rodrigues), i.e. two fields with the coefficients sin t and 1 - cos t. The
// Laplacian response of each field is therefore computed once per region partition and a slider tick only
// recombines them (editor.hpp) — exact, not an approximation.
#pragma once

#include "facebooth/core/mesh.hpp"
#include "facebooth/edit/controls.hpp"
#include "facebooth/edit/edit_list.hpp"
#include "facebooth/regions/regions.hpp"

#include <vector>

namespace facebooth::edit {

struct OperatorFields {
  std::vector<int> vertices;   // the control's core vertices (sorted; the region's cores together)
  std::vector<MatX3d> fields;  // displacement per unit coefficient, RIG frame (mm), rows aligned with `vertices`
};

// The fields of `spec` on `region` (selected for spec.part). \throw InvalidInputError when the region is not
// available (its reason in the message) or a landmark the operator needs is not usable.
OperatorFields operatorFields(const ControlSpec& spec, const regions::FaceContext& face,
                              const regions::Region& region);

// The coefficients c_k of spec's fields for the resolved slider values (same count as operatorFields' fields).
std::vector<double> operatorCoefficients(const ControlSpec& spec, const EditState& state);

}  // namespace facebooth::edit
