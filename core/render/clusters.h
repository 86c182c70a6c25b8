// Clusters: an object's small faces grouped into radiosity elements, so that
// the mesh follows the element size and not the model's tessellation
// (docs/forward.md, "Clusters"; after Smits, Arvo and Greenberg 1994 and
// Sillion 1995, without their hierarchy of clusters).
//
// A cluster stands for adjacent pieces of one object's small polygons (none
// emitting, whose own elements would be under an eighth of a full element's
// area: small faces and thin strips), of at least two polygons or three
// pieces, whose area projected onto their mean plane is at least
// cos(kClusterCone) of their area, none turned more than twice kClusterCone
// from their mean, and whose bounding box has a diagonal no longer than a
// full element's (a square of the element size: sqrt(2) times it). It is one element (one radiosity unknown):
// its faces, the model's own triangles, are what rays meet and where its sample points lie; a planar proxy
// rectangle (the faces' mean plane, the area their fronts project onto it) is what its form factors integrate
// over.
#pragma once

#include <vector>

#include "core/geometry/scene.h"
#include "core/render/mesh.h"

namespace lumiere {

// What a cluster's proxy may lose: its pieces' mean cosine to the proxy's
// normal (the area they project onto its plane over their area) is at least
// cos(30 deg) = 0.87, as for a spherical cap of 43 degrees or a scan's
// noise of about that slope; no piece turns more than 60 degrees from it.
// The indirect light a cluster receives through the proxy's normal is then
// off by 13% at most on average over its pieces.
inline constexpr double kClusterCone = M_PI / 6;

// An object's clusters.
struct ObjectClusters {
  // The pieces of its small polygons: each triangle halved across its
  // longest edge until no edge is longer than half the element size; their
  // polygons.
  std::vector<ClusterFace> faces;
  std::vector<int> polygon;
  // The faces of each cluster: adjacent (a corner in common), of at least two
  // polygons or three pieces, in the order grown (nearest the first first).
  std::vector<std::vector<int>> groups;
  // Per polygon: some of its faces are in a cluster; its faces that are in
  // none are `leftover`, each its own element. The other polygons are meshed
  // as if there were no clusters.
  std::vector<uint8_t> clustered;
  std::vector<int> leftover;
};
// small[p]: polygon p may be clustered (mesh.cpp: none emitting or textured,
// and its own elements would be under an eighth of element_size^2 on average).
ObjectClusters ClusterObject(const Scene& scene, const Object& object, double element_size,
                             const std::vector<uint8_t>& small);

// The cluster element of object `o` for clusters.groups[group]: its faces,
// proxy, area and centroid (area 0 where its faces have none).
Element ClusterElement(int o, const ObjectClusters& clusters, size_t group);

// k^2 points on a cluster's faces, stratified by area along the faces' order.
std::vector<Eigen::Vector3d> ClusterPoints(const std::vector<ClusterFace>& faces, int k);

}  // namespace lumiere
