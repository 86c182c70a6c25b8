// The scene model: objects -> polygons -> triangles, with materials that may
// emit. Read from a bundle's scene.obj (+ scene.mtl) by obj_reader.h.
//
// A polygon's front is the side from which its vertices run counter-clockwise
// (docs/bundle_format.md): its front normal is the right-handed Newell normal
// of its vertex loop. Surfaces reflect and emit on their front only.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace lumiere {

struct Material {
  std::string name;
  Eigen::Vector3d Ke = Eigen::Vector3d::Zero();  // emitted radiance (unit of Ke)
  bool ke_unknown = false;                       // `Ke -1 -1 -1`: an emitter of unknown radiance
  bool defined = false;                          // found in an MTL file (else only named by usemtl)

  bool IsEmitter() const { return ke_unknown || Ke.maxCoeff() > 0; }
};

struct Triangle {
  std::array<int, 3> v;  // indices into Scene::positions, counter-clockwise seen from the front
  int polygon = 0;       // index into Object::polygons
};

struct Polygon {
  std::vector<int> position;                         // indices into Scene::positions (loop order)
  std::vector<int> texcoord;                         // indices into Scene::texcoords, or -1 each
  std::vector<int> normal;                           // indices into Scene::normals, or -1 each
  int material = -1;                                 // index into Scene::materials, -1 for none
  int line = 0;                                      // line of the `f` statement in scene.obj
  Eigen::Vector3d front = Eigen::Vector3d::UnitZ();  // unit front normal
  double area = 0;                                   // m^2, sum of its triangles' areas
  bool planar = true;

  bool HasTexcoords() const;
};

struct Object {
  std::string name;
  int line = 0;  // line of the `o`/`g` that named it (0 for the implicit one)
  std::vector<Polygon> polygons;
  std::vector<Triangle> triangles;
  // Lines of faces whose winding the reader turned to agree with their
  // neighbours (core/geometry/surfaces.h RepairOrientation), ascending.
  std::vector<int> turned_lines;

  double Area() const;
};

// A triangle of a face with a normal at every corner (OBJ `vn`), as read:
// what shading interpolates (core/render/synthetic.h), kept when the merge
// of near-planar faces (core/geometry/surfaces.h) replaces the face.
struct ShadingFace {
  std::array<int, 3> position{};  // indices into Scene::positions
  std::array<int, 3> normal{};    // indices into Scene::normals
  int object = 0;
};

struct Scene {
  std::vector<Eigen::Vector3d> positions;  // metres, world frame
  std::vector<Eigen::Vector2d> texcoords;  // OBJ (u, v); (0, 0) is the image's bottom-left
  std::vector<Eigen::Vector3d> normals;
  std::vector<Material> materials;
  std::vector<Object> objects;  // in the order of scene.obj (index map ids 1..N)
  // Triangles as the file gave them, before coplanar faces were merged
  // (core/geometry/surfaces.h); 0 where nothing was merged.
  size_t triangles_read = 0;
  // The smooth-shaded faces as read, once MergeCoplanar has run (it may
  // have merged some away); before, CornerNormalFaces(*this) gives them.
  std::vector<ShadingFace> shading_faces;

  // Index of the object with this name, or nullopt.
  std::optional<int> FindObject(const std::string& name) const;
  // Index of the material with this name, or nullopt.
  std::optional<int> FindMaterial(const std::string& name) const;

  const Material* MaterialOf(const Polygon& polygon) const;
  bool PolygonEmits(const Polygon& polygon) const;
  // An object emits when any of its polygons does.
  bool ObjectEmits(const Object& object) const;
  // Whether any of an object's polygons has a material of unknown Ke (`Ke -1 -1 -1`).
  bool ObjectKeUnknown(const Object& object) const;
  // Ke per object from its materials (0 where unknown or not emitting).
  std::vector<Eigen::Vector3d> KnownKe() const;

  size_t TriangleCount() const;
  // Bounds of the vertices that faces use.
  Eigen::AlignedBox3d Bounds() const;
};

// The largest angle between a corner normal and its face's own normal that
// shading follows (radians, 30 degrees: a curve's faces lean from its
// normals by half the angle each spans, under 30 degrees for any curve of 6
// faces or more round; a box exported smooth-shaded averages its corners'
// normals 54.7 degrees off every face).
inline constexpr double kMaxShadingTilt = M_PI / 6;

// The triangles of every face of `scene` with a normal at each corner, each
// within kMaxShadingTilt of the face's own normal.
std::vector<ShadingFace> CornerNormalFaces(const Scene& scene);

// Newell's normal of a vertex loop: its direction is the right-handed normal
// of the loop and its length twice the area of a planar loop.
Eigen::Vector3d NewellNormal(const std::vector<Eigen::Vector3d>& loop);

// Ear clipping costs about n^2 (4,096 vertices: about 0.1 s): the reader
// refuses a non-convex polygon of more (core/io/obj_reader.h), the coplanar
// merge makes none (core/geometry/surfaces.h). Convex polygons of any size
// are a linear fan.
inline constexpr size_t kMaxConcaveVertices = 4096;

// Triangulates a simple polygon loop by ear clipping in the plane of its
// Newell normal. Returns triangles as index triples into `loop`, each with the
// loop's orientation; zero-area ears (collinear runs) are dropped.
// A convex loop (no reflex vertex in the plane of its Newell normal, within
// round-off) is triangulated as a fan from its last vertex in linear time:
// the triangles ear clipping makes of it. Ear clipping of any other loop
// costs about n^2 (see kMaxConcaveVertices in core/io/obj_reader.h).
std::vector<std::array<int, 3>> TriangulateLoop(const std::vector<Eigen::Vector3d>& loop);
bool IsConvexLoop(const std::vector<Eigen::Vector3d>& loop);

}  // namespace lumiere
