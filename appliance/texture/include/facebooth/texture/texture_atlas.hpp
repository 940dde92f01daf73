// Texture atlas: the white-light frames of the booth's cameras blended by view angle and visibility
// into one texture atlas (and per-vertex colour) of a mesh in the rig frame.
#pragma once

#include "facebooth/calibration/rig.hpp"
#include "facebooth/core/mesh.hpp"

#include <opencv2/core.hpp>

#include <array>
#include <span>
#include <string>
#include <vector>

namespace facebooth::texture {

// One camera's white-light frame and its calibration.
struct TextureView {
  std::string name;           // "left", "centre", "right"; the view named "centre" is the colour reference
  calib::DeviceModel camera;  // rig-frame calibration of the camera (with lens distortion)
  cv::Mat image;              // white-light frame: CV_8UC3 RGB (R first) or CV_8UC1 mono, sRGB-encoded
                              // like a camera ISP's output; size = camera.width × camera.height
};

// Blending weight of view k at a surface point p with unit normal n (see README "Blending"):
//   w_k = angle^viewAnglePower × smoothstep(min(1, d / edgeFeatherPx)),
//   angle = (cos θ − cos maxViewAngle) / (1 − cos maxViewAngle) clamped to [0, 1], θ = angle between
//   n and the ray p → camera centre; d = distance (px) of p's pixel to the nearest image border,
//   silhouette or depth edge of the mesh in that view; w_k = 0 where p is occluded in view k.
// Every factor is continuous on the surface, so the blend has no seam where the best view changes.
struct AtlasParams {
  int atlasSize = 4096;               // px, side of the square atlas (64..16384)
  double texelMm = 0;                 // mm, nominal texel size on the surface; 0 = the finest that fits the
                                      // atlas (never finer than maxTexelsPerPixel allows). An explicit value
                                      // that does not fit is coarsened until it does (logged, reported).
  double maxTexelsPerPixel = 1.0;     // texels per camera pixel at most (finer only interpolates the camera)
  int paddingTexels = 4;              // texels of dilation around every chart (mip-mapping, bilinear)
  double maxViewAngleDeg = 80.0;      // degrees, views seeing the surface more obliquely do not contribute
  double occlusionToleranceMm = 1.0;  // mm, a point is visible when its depth is within this of the z-buffer
  double viewAnglePower = 2.0;        // exponent of the view-angle factor of the weight (≥ 0)
  double edgeFeatherPx = 24.0;        // px, the weight ramps from 0 at an image border / occlusion edge to its
                                      // full value at this distance (> 0)
  double depthEdgeMm = 5.0;           // mm, a depth jump between neighbouring pixels that counts as an
                                      // occlusion edge (> occlusionToleranceMm)
  bool equalizeExposure = true;       // estimate a per-view RGB gain (linear light) from overlapping regions,
                                      // the "centre" view (else the first) as reference
};

struct AtlasReport {
  int charts = 0;                 // charts packed into the atlas
  double texelMm = 0;             // mm, nominal texel size used (see AtlasParams::texelMm)
  double atlasFill = 0;           // fraction of atlas texels used (charts and their padding)
  std::vector<double> viewShare;  // per view: fraction of the surface area where it has the largest weight
  std::vector<std::array<double, 3>> viewGain;  // per view: RGB gain applied (linear light), reference = 1
  double untexturedFraction = 0;                // fraction of the surface area seen by no view (colour filled from the
                                                // neighbouring seen surface)
  double ms = 0;                                // wall time (ms)
};

// Builds the atlas of `mesh` (rig frame, mm, triangles CCW seen from outside) from `views`:
// fills mesh.TC/FTC (u right, v up, origin bottom-left, per mesh.hpp), mesh.texture (CV_8UC3 RGB,
// atlasSize²), mesh.textureName = "texture.png" and mesh.C (per-vertex blended colour). V and F are
// left unchanged. Each texel's colour is the blend of every view at the texel's 3D point (weights
// above), so chart borders carry no seam. Visibility: a z-buffer of the mesh per view at the image
// resolution, projected with the lens distortion.
// Time: O(F + V·views + texels·views); ~0.2 s for 150k vertices and three 1456×1088 views on 2 cores.
// \throw InvalidInputError on an empty/invalid mesh, no views, an image that is empty, of another type
// or of a size other than its camera's, an invalid camera or out-of-range params.
void buildTextureAtlas(Mesh& mesh, std::span<const TextureView> views, const AtlasParams& params = {},
                       AtlasReport* report = nullptr);

}  // namespace facebooth::texture
