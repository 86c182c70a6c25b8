// Form factors by hemicube (Cohen and Greenberg 1985, "The hemi-cube: a
// radiosity solution for complex environments"), with a Z-buffer or with the
// A-buffer of docs/method.md ("Forward rendering").
//
// The hemicube sits on the receiving differential area (x, n): a top face
// z = 1 over [-1, 1]^2 (R x R cells) and four side faces over [-1, 1] x [0, 1]
// (R x R/2 cells each), in a frame (u, v, n). Cell size 2 / R. Each cell
// holds its delta form factor, the form factor of the cell seen from x
// (cell centre (a, b) on the face, area dA = (2 / R)^2):
//   top:  dF = dA / (pi (a^2 + b^2 + 1)^2)
//   side: dF = z dA / (pi (a^2 + z^2 + 1)^2)   (z the height along n)
// (Cohen and Wallace, "Radiosity and Realistic Image Synthesis", 1993,
// section 5.3). The polygons are clipped in 3D to each face's frustum
// (the four planes through x and the face's edges, and a near plane
// D >= 1e-7 m), so a polygon crossing the horizon keeps only its part above.
//
// Z-buffer: per cell, the nearest polygon at the cell centre (point sampling);
// the cell's dF goes to that polygon.
//
// A-buffer: per cell an 8 x 8 grid of sub-cells; a polygon's coverage of the
// cell is a 64-bit mask (bit 8 sy + sx for sub-cell (sx, sy)). Each edge of a
// projected polygon gives the mask of the sub-cells on its inner side from a
// precomputed table indexed by where the edge's line enters and leaves the
// cell (32 boundary positions, 8 per side at k / 8 of the side, counter-
// clockwise from the cell's (0, 0) corner): EdgeMask(entry, exit), the
// sub-cells whose centres lie left of the segment from boundary point `entry`
// to boundary point `exit`. A polygon's mask is the AND of its edges' masks.
// Polygons must be convex (mesh elements are triangles and convex quads;
// clipping keeps them convex): a convex polygon is the intersection of the
// half-planes of its edges' lines, so the AND of the line masks is exact also
// in cells holding a vertex (no slower path is needed); an edge line that
// misses the cell leaves it fully inside or fully outside. Per cell, the
// fragments (polygon, mask, depth) are kept sorted front to back; a new
// fragment fully hidden by the union of the nearer ones is destroyed, and
// fragments that the new one (with the nearer ones) hides completely are
// destroyed (an inserted full fragment destroys all those behind it). The
// cell's dF goes to each polygon weighted by its visible sub-cells, front to
// back: dF x popcount(mask & ~nearer) / 64. Depth is the inverse distance
// along the cell's direction, linear on the face, taken at the cell centre
// clamped to the polygon's projected bounding box.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace lumiere {

enum class HemicubeBuffer { kZBuffer, kABuffer };

// A convex planar polygon to project: `corners` (3 to 8) vertices
// counter-clockwise seen from its front. A polygon whose front faces x
// receives its form factor in row[id]; one seen from behind, or with id < 0,
// only occludes.
struct HemicubePolygon {
  const Eigen::Vector3d* v = nullptr;
  int corners = 0;
  int id = -1;
};

class Hemicube {
 public:
  // cells: R, even, 2 to 4096 (R x R top cells, R x R/2 per side face).
  Hemicube(int cells, HemicubeBuffer buffer);

  // Adds weight x F(x -> polygon) to row[polygon.id] for every polygon seen,
  // skipping the polygon whose id is `skip` (the receiver itself).
  void Accumulate(const Eigen::Vector3d& x, const Eigen::Vector3d& n,
                  const std::vector<HemicubePolygon>& polygons, double weight, double* row, int skip = -1);

  int cells() const { return cells_; }
  HemicubeBuffer buffer() const { return buffer_; }
  // Sum of all delta form factors (1 up to the quadrature error).
  double DeltaSum() const;

 private:
  struct Fragment {
    float depth;  // inverse distance: larger is nearer
    int id;
    uint64_t mask;
  };
  void Project(const Eigen::Vector3d* local, int corners, int id, const Eigen::Vector3d& normal, double c);
  void Rasterise(int face, const Eigen::Vector2d* p, int count, int id, const Eigen::Vector3d& w_gradient);
  void Insert(int cell, const Fragment& fragment);

  int cells_;
  HemicubeBuffer buffer_;
  std::vector<double> delta_;  // per cell: top R x R, then 4 sides of R x R/2
  // Z-buffer.
  std::vector<float> depth_;
  std::vector<int> id_;
  // A-buffer.
  std::vector<std::vector<Fragment>> fragments_;
  std::vector<int> touched_;
};

// The precomputed edge table: the sub-cells (bit 8 sy + sx) whose centres lie
// on the left of the segment from boundary position `entry` to `exit` (0 to
// 31; positions as in the header comment). Ties (a centre on the line) go to
// exactly one of the two directions, so the masks of an edge shared by two
// polygons partition the cell.
uint64_t EdgeMask(int entry, int exit);

// Boundary position (0 to 31) nearest a point on the unit cell's boundary.
int BoundaryPosition(const Eigen::Vector2d& p);

// The A-buffer coverage mask of a convex polygon (counter-clockwise or
// clockwise) given in the coordinates of a unit cell [0, 1]^2: the AND of its
// edges' table masks. Exposed for tests.
uint64_t CoverageMask(const Eigen::Vector2d* polygon, int count);

}  // namespace lumiere
