// The scene's faces as connected surfaces: which faces share an edge, and
// what follows from it. Both passes run once per scene, after reading it
// (core/io/bundle.h LoadSceneFile), and cost about linear time in the faces.
//
// - RepairOrientation: faces wound against their neighbours are turned.
//   Faces are connected where they share an edge (vertices at one position
//   are one vertex, whatever their indices) that exactly two faces use. Each
//   connected surface of an object is made consistent from its largest face
//   outwards; which of its two windings is kept then follows one rule:
//     closed (every edge has two faces): outward, a positive enclosed volume;
//       except the room's shell (a closed surface whose bounds hold every
//       other object's), which faces into the room;
//     open: the winding of the larger part of its area (a consistently wound
//       open surface is never turned: its back stays black, as the bundle
//       format says).
//   A surface that cannot be made consistent (a Moebius band) is left as it
//   is. Every turned face is listed in Object::turned_lines.
//
// - MergeCoplanar: adjacent faces of one object, one material and one plane
//   become one polygon, so the radiosity mesh and the textured rung see a
//   wall, not how an exporter happened to cut it. A merge needs one boundary
//   loop (a region with a hole, or touching itself at a vertex, stays as it
//   was), agreeing texture coordinates along shared edges, and faces within
//   kCoplanarAngle and kCoplanarDistance of the first face's plane; or, near-
//   planar, faces within kNearPlanarAngle and kNearPlanarDistance of the
//   region's least-squares plane, onto which the merged outline is then
//   projected (its moved corners become new positions; the faces it replaces
//   are gone, so the ray caster, the index map and the radiosity mesh all see
//   the flattened polygon). A region that is not one polygon near-planar is
//   tried exactly coplanar. A merged polygon is flat (no corner normals);
//   the faces it replaced keep their corner normals for shading
//   (Scene::shading_faces), so a smooth-shaded curve flattened within 1 mm
//   for the radiosity mesh is still shaded as the curve.
#pragma once

#include <string>
#include <vector>

#include "core/geometry/scene.h"

namespace lumiere {

// Faces whose normals differ by more are not merged (radians; 1e-4 is 0.006
// degrees: a face of 5 cm written with 7 significant digits in a 10 m room
// tilts by about 1e-5, a scan's 0.5 mm jitter on 12 cm faces by 4e-3).
inline constexpr double kCoplanarAngle = 1e-4;
// ... or whose vertices lie farther from the first face's plane than this
// fraction of the scene's extent (1e-6: 10 micrometres in a 10 m room).
inline constexpr double kCoplanarDistance = 1e-6;
// Near-planar regions (a scan's or an exporter's noise on a flat wall) merge
// too, flattened onto their least-squares plane: every vertex within this
// many metres of it (1 mm: below what registration resolves, about 2 mm on
// the rooms measured, and below a 640-pixel-wide photo's pixel at 1 m; a
// form factor changes by about this over the distance, < 0.4% at the 0.3 m
// elements' size) ...
inline constexpr double kNearPlanarDistance = 1e-3;
// ... and every face's normal within this angle of the plane's (radians, 20
// degrees: a face tilted more lies within 1 mm of the plane only if it is
// under 3 mm across).
inline constexpr double kNearPlanarAngle = 0.35;

// One object's repair.
struct OrientationRepair {
  int object = 0;
  std::vector<int> lines;  // the turned faces' lines, ascending
  std::string rule;        // why: "to agree with their neighbours", "outward: the surface is closed", ...
};

// Turns faces as the header says; returns one entry per object changed.
std::vector<OrientationRepair> RepairOrientation(Scene* scene);

struct CoplanarMerge {
  size_t polygons_before = 0, polygons_after = 0;
  size_t triangles_before = 0, triangles_after = 0;
  size_t flattened_polygons = 0;  // merged near-planar regions
  double largest_move = 0;        // metres, the farthest a corner was moved onto its plane
};

CoplanarMerge MergeCoplanar(Scene* scene);

}  // namespace lumiere
