// Hierarchical radiosity (docs/method.md, "Forward rendering"; Hanrahan,
// Salzman and Aupperle, "A Rapid Hierarchical Radiosity Algorithm",
// SIGGRAPH 1991, with the BF refinement of its section 4).
//
// Each polygon of the scene is the root of a quadtree of elements (a
// quadrilateral splits at its edge midpoints into four, a triangle into its
// four midpoint triangles). Light moves along gathering links between
// elements of any level, receiver p <- source q, each holding the form factor
// F_pq (the point-to-polygon closed form of form_factor.h averaged over p by
// 2 x 2 Gauss points, 3 on a triangle, times the visible fraction of v^2
// Embree rays; F_max and F_min below are over those points and p's corners). A link
// is subdivided (the larger of its two elements; HSA's "Refine") while its
// error estimate, in radiosity on the receiver,
//
//   err = rho_p [ B_q (F_max - F_min)                (the kernel across p)
//               + B_q F (when 0 < V < 1)              (a shadow edge across p)
//               + F max_c |B_c - B_q| ]               (B across q's children)
//
// exceeds epsilon x the radiosity the link carries, rho_p B_q F (or a floor,
// a fraction of the scene's mean emitted radiosity, for faint links), and
// one of the elements is still above min_area. Starting from B = E, each
// iteration gathers every link (H_p = sum F_pq B_q), pushes each element's
// gathered irradiance down to its leaves (B_leaf = E + rho sum of its and its
// ancestors' H) and pulls B up as area-weighted means; then every link is
// checked again with the new B (a wall lit only now gets its links refined).
// Polygon by polygon (Gauss-Seidel over the quadtrees), until the largest
// change of a leaf's B is under `tolerance` x the largest B and no link was
// refined, or after max_iterations.
#pragma once

#include <Eigen/Core>
#include <array>
#include <deque>
#include <map>
#include <utility>
#include <vector>

#include "core/geometry/scene.h"
#include "core/render/mesh.h"
#include "core/render/radiosity.h"

namespace lumiere {

class RayCaster;

struct HierarchicalOptions {
  // BF threshold, dimensionless: a link's error estimate (above) may be up to
  // epsilon x the radiosity it carries to its receiver (rho_p B_q F_pq,
  // unoccluded) before it is refined.
  double epsilon = 0.5;
  // Links carrying less than min_contribution x the scene's mean emitted
  // radiosity (sum E A / sum A) are judged as if they carried that much (the
  // faint links need no relative accuracy).
  double min_contribution = 0.1;
  // m^2: an element no larger than this is not subdivided (HSA's A_eps).
  // 0: (the scene's largest extent / 64)^2.
  double min_area = 0;
  int visibility_samples = 2;  // v: v^2 rays per link, receiver points to source points
  int max_iterations = 64;     // gather + push-pull + re-refinement sweeps
  double tolerance = 1e-4;     // stop when max |dB| over the leaves <= tolerance x max B
  // The nodes and links may take this many GiB; refinement that would pass
  // it stops with a LimitError (a small epsilon on a large scene).
  double max_memory_gib = 4;
  void Check() const;
};

struct HierarchicalLink {
  int source = -1;       // the emitting node q (index into nodes())
  float F = 0;           // F_pq, visibility included
  float unoccluded = 0;  // F_pq without visibility
  float spread = 0;      // F_max - F_min over the receiver's quadrature points and corners (unoccluded)
  float visible = 1;     // visible fraction of the link's rays
};

// A quadtree element (HSA's "Patch").
struct HierarchicalNode {
  Element geometry;  // corners, centroid, normal, area (m^2), object and polygon
  int parent = -1;
  std::array<int, 4> children{-1, -1, -1, -1};
  Eigen::Vector3d rho = Eigen::Vector3d::Zero();       // diffuse reflectance
  Eigen::Vector3d E = Eigen::Vector3d::Zero();         // emitted radiosity (pi Ke)
  Eigen::Vector3d B = Eigen::Vector3d::Zero();         // radiosity: E + gathered (leaves), area mean (others)
  Eigen::Vector3d gathered = Eigen::Vector3d::Zero();  // rho x this node's own links' irradiance
  // Radiosity gained in the last sweep, which the receivers' links have not
  // yet gathered (the convergence measure).
  Eigen::Vector3d unshot = Eigen::Vector3d::Zero();
  // Irradiance at a leaf, its and its ancestors' links summed (after Solve):
  // all of it, and only what the sources reflect (sum F (B_q - E_q)).
  Eigen::Vector3d H = Eigen::Vector3d::Zero();
  Eigen::Vector3d H_indirect = Eigen::Vector3d::Zero();
  // The irradiance of this node's own links (sum F_pq B_q and sum F_pq (B_q - E_q)).
  Eigen::Vector3d H_own = Eigen::Vector3d::Zero();
  Eigen::Vector3d H_own_indirect = Eigen::Vector3d::Zero();
  std::vector<HierarchicalLink> links;  // gathering links, this node receiving

  bool Leaf() const { return children[0] < 0; }
};

struct HierarchicalStats {
  int roots = 0, nodes = 0, leaves = 0, links = 0;
  int iterations = 0;
  int refined = 0;      // links replaced by finer ones after the first pass
  double residual = 0;  // max |dB| / max B at the last sweep
  double floor = 0;     // min_contribution x the mean emitted radiosity (radiosity units)
  double min_area = 0;  // m^2, as used
};

class HierarchicalRadiosity {
 public:
  // Solves for reflectances `rho` per object and the materials' emission
  // (`Ke` per object overrides it where given, as RadiositySystem::Solve).
  // `occluders` may be null (no visibility). `progress` gets the fraction of
  // max_iterations done; returning false cancels (std::runtime_error).
  HierarchicalRadiosity(const Scene& scene, const std::vector<Eigen::Vector3d>& rho,
                        const HierarchicalOptions& options, const RayCaster* occluders,
                        const std::vector<Eigen::Vector3d>* Ke = nullptr, const Progress& progress = {});

  const std::deque<HierarchicalNode>& nodes() const { return nodes_; }
  const std::vector<int>& roots() const { return roots_; }
  const HierarchicalStats& stats() const { return stats_; }

  // The leaf of polygon (object, polygon) holding point x (its plane's
  // nearest; -1 when the polygon has no element).
  int LeafAt(int object, int polygon, const Eigen::Vector3d& x) const;

  // Per element of `mesh` (of the same scene), the mean over its k^2 points
  // (Element::Points) of the leaves' radiosity B, irradiance H or reflected
  // part of the irradiance H_indirect there: what RadiositySystem::Solve's
  // B, H and synthetic.h's IndirectIrradiance give per element.
  enum class Quantity { kRadiosity, kIrradiance, kIndirectIrradiance };
  std::vector<Eigen::Vector3d> SampleMesh(const Mesh& mesh, Quantity quantity, int k = 2) const;

  // A final gather over the hierarchy's links: the reflected part of the
  // irradiance at each element of `mesh`, sum over the links of its leaf and
  // the leaf's ancestors of F(centroid -> q) V (B_q - E_q), with the
  // point-to-polygon closed form from the element's own centroid and the
  // visible fraction of v^2 rays from its points to q's. A leaf's links
  // cover every source once, so this keeps the hierarchy's sources but
  // replaces the receiver's mean form factor by the element's own: the
  // piecewise-constant receiver error, which dominates (Cornell box, epsilon
  // 0.3: 10-20% per element), is gone. `occluders` may be null.
  std::vector<Eigen::Vector3d> GatherIndirect(const Mesh& mesh, const RayCaster* occluders,
                                              int visibility_samples = 2) const;

 private:
  HierarchicalLink EstimateLink(int p, int q) const;
  double Error(int p, const HierarchicalLink& link) const;
  bool TooCoarse(int p, const HierarchicalLink& link) const;
  bool Splittable(int node) const;
  void Subdivide(int node);
  void Refine(int p, int q);
  void Link(int p, int q, const HierarchicalLink& link);
  void Gather(int node);
  double PushPull(int node, const Eigen::Vector3d& down, const Eigen::Vector3d& down_indirect);
  bool Reachable(int p, int q) const;
  // Every few thousand refinement steps: the memory limit and the progress
  // callback (Cancelled when it says stop).
  void Guard();

  HierarchicalOptions options_;
  const RayCaster* occluders_;
  std::deque<HierarchicalNode> nodes_;
  std::vector<int> roots_;
  std::map<std::pair<int, int>, std::vector<int>> polygon_roots_;  // (object, polygon) -> roots
  HierarchicalStats stats_;
  double floor_ = 0, min_area_ = 0;
  Progress progress_;
  size_t steps_ = 0, links_made_ = 0;
};

}  // namespace lumiere
