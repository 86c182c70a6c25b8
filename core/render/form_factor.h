// Form factors by ray casting: the point-to-polygon form factor in closed
// form, with visibility sampled by Embree rays.
//
// The differential area at x (unit normal n) to a planar polygon P:
//   F = 1 / (2 pi) * sum_k theta_k * n . (R_k x R_k+1) / |R_k x R_k+1|,
// R_k = v_k - x, theta_k the angle between R_k and R_k+1 (Lambert; Baum,
// Rushmeier and Winget 1989, "Improving radiosity solutions through the use
// of analytically determined form-factors"). P is first clipped to the half
// space in front of x, and only P's front (counter-clockwise side) emits, so a
// polygon that x sees from behind gives 0.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

namespace lumiere {

class RayCaster;

// Unoccluded form factor from the differential area (x, n) to the polygon.
double PointToPolygonFormFactor(const Eigen::Vector3d& x, const Eigen::Vector3d& n,
                                const std::vector<Eigen::Vector3d>& polygon);

// Same, for the first `count` (3 to 8) corners of `polygon` (no allocation).
double PointToPolygonFormFactor(const Eigen::Vector3d& x, const Eigen::Vector3d& n,
                                const Eigen::Vector3d* polygon, int count);

// Patch-to-patch form factor F(receiver -> emitter) by averaging the
// point-to-polygon one over an n x n grid of receiver points (for a
// parallelogram receiver given by its first three corners, or stratified
// over a triangle). Unoccluded. Used for the closed-form tests and for near
// element pairs.
double PolygonToPolygonFormFactor(const std::vector<Eigen::Vector3d>& receiver,
                                  const std::vector<Eigen::Vector3d>& emitter, int n);

// Points stratified over a triangle: k^2 points, one in each of the k^2
// sub-triangles of its regular subdivision (their centroids).
std::vector<Eigen::Vector3d> TrianglePoints(const std::array<Eigen::Vector3d, 3>& triangle, int k);

// The fraction of `targets` visible from x (rays stop short of each target by
// `epsilon` metres at both ends). Targets behind x's tangent plane (normal n)
// are left out: the form factor has already clipped those parts away, so
// counting them as occluded would darken twice.
double Visibility(const RayCaster& caster, const Eigen::Vector3d& x, const Eigen::Vector3d& n,
                  const std::vector<Eigen::Vector3d>& targets, double epsilon = 1e-4);

// Visibility from a smooth-shaded point: the targets in front of its shading
// plane (normal `shading`) are counted, as above, and those behind the
// face's own plane (normal `face`) are blocked by the face itself, which the
// rays, leaving x at epsilon, would step over. `caster` null: nothing else
// can be in the way (OccluderPlanes). Visibility is the case shading = face.
double ShadedVisibility(const RayCaster* caster, const Eigen::Vector3d& x, const Eigen::Vector3d& shading,
                        const Eigen::Vector3d& face, const std::vector<Eigen::Vector3d>& targets,
                        double epsilon = 1e-4);

// Area-to-area visibility: the fraction of the rays from origins[a] to
// targets[(a + shift) % m] that are unoccluded, one ray per origin (origins
// spread over the receiver, targets over the emitter; a receiver partly
// covered by another surface sees in part). Targets behind the receiver's
// plane (normal n) are left out as above.
double PairVisibility(const RayCaster& caster, const std::vector<Eigen::Vector3d>& origins,
                      const Eigen::Vector3d& n, const std::vector<Eigen::Vector3d>& targets, int shift,
                      double epsilon = 1e-4);

// What Visibility and PairVisibility give where nothing can be in the way
// (OccluderPlanes::MayOcclude false, core/geometry/raycaster.h), without a ray: 1 when
// some target (some origin's target) is in front of the receiver's plane,
// else 0.
double UnoccludedVisibility(const Eigen::Vector3d& x, const Eigen::Vector3d& n,
                            const std::vector<Eigen::Vector3d>& targets);
double UnoccludedPairVisibility(const std::vector<Eigen::Vector3d>& origins, const Eigen::Vector3d& n,
                                const std::vector<Eigen::Vector3d>& targets, int shift);

}  // namespace lumiere
