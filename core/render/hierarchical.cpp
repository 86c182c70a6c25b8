#include "core/render/hierarchical.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/geometry/raycaster.h"
#include "core/render/form_factor.h"

namespace lumiere {

void HierarchicalOptions::Check() const {
  if (!(epsilon > 0) || !std::isfinite(epsilon))
    throw std::invalid_argument(
        "hierarchical epsilon must be positive (a fraction of the mean emitted radiosity), got " +
        std::to_string(epsilon));
  if (!(min_area >= 0) || !std::isfinite(min_area))
    throw std::invalid_argument("hierarchical min area must be >= 0 m^2 (0: automatic), got " +
                                std::to_string(min_area));
  if (visibility_samples < 1 || visibility_samples > 16)
    throw std::invalid_argument("hierarchical visibility samples must be 1 to 16, got " +
                                std::to_string(visibility_samples));
  if (max_iterations < 1) throw std::invalid_argument("hierarchical max iterations must be >= 1");
  if (!(min_contribution >= 0) || !std::isfinite(min_contribution))
    throw std::invalid_argument("hierarchical min contribution must be >= 0, got " +
                                std::to_string(min_contribution));
  if (!(tolerance > 0)) throw std::invalid_argument("hierarchical tolerance must be positive");
  if (!(max_memory_gib > 0) || !std::isfinite(max_memory_gib))
    throw std::invalid_argument("the memory limit must be a positive number of GiB");
}

namespace {

// Signed distance of x inside a convex planar element: the smallest over its
// edges of the in-plane distance to the edge's line, positive inside.
double InsideScore(const Element& e, const Eigen::Vector3d& x) {
  double score = std::numeric_limits<double>::infinity();
  for (int c = 0; c < e.corners; ++c) {
    const Eigen::Vector3d& a = e.v[c];
    const Eigen::Vector3d edge = e.v[(c + 1) % e.corners] - a;
    score = std::min(score, edge.cross(x - a).dot(e.normal) / edge.norm());
  }
  return score;
}

// Quadrature points of an element for its mean form factor, equal weights:
// the 2 x 2 Gauss-Legendre points of a quadrilateral's bilinear map (exact
// for bicubics on a parallelogram), the 3-point rule of degree 2 on a
// triangle (barycentric 2/3, 1/6, 1/6; Strang and Fix). The stratified
// midpoints at 1/4 and 3/4 overestimate by 2% the mean over a unit square
// of its form factor to a parallel one 1 m above (0.2038 for 0.1998).
std::vector<Eigen::Vector3d> QuadraturePoints(const Element& e) {
  if (e.corners == 3)
    return {(4 * e.v[0] + e.v[1] + e.v[2]) / 6, (e.v[0] + 4 * e.v[1] + e.v[2]) / 6,
            (e.v[0] + e.v[1] + 4 * e.v[2]) / 6};
  const double g = 0.5 / std::sqrt(3.0);
  std::vector<Eigen::Vector3d> points;
  for (const double s : {0.5 - g, 0.5 + g})
    for (const double t : {0.5 - g, 0.5 + g})
      points.push_back((1 - s) * (1 - t) * e.v[0] + s * (1 - t) * e.v[1] + s * t * e.v[2] +
                       (1 - s) * t * e.v[3]);
  return points;
}

Element Child(const Element& parent, const std::array<Eigen::Vector3d, 4>& v, int corners) {
  Element e = parent;
  e.v = v;
  e.corners = corners;
  e.vertex = {-1, -1, -1, -1};
  Eigen::Vector3d newell = Eigen::Vector3d::Zero(), sum = Eigen::Vector3d::Zero();
  for (int i = 0; i < corners; ++i) {
    newell += v[i].cross(v[(i + 1) % corners]);
    sum += v[i];
  }
  e.area = 0.5 * newell.norm();
  e.centroid = sum / corners;  // the children of a planar quadrilateral are near-parallelograms
  return e;
}

}  // namespace

HierarchicalRadiosity::HierarchicalRadiosity(const Scene& scene, const std::vector<Eigen::Vector3d>& rho,
                                             const HierarchicalOptions& options, const RayCaster* occluders,
                                             const std::vector<Eigen::Vector3d>* Ke, const Progress& progress)
    : options_(options), occluders_(occluders), progress_(progress) {
  options.Check();
  if (rho.size() != scene.objects.size())
    throw std::invalid_argument("hierarchical radiosity: " + std::to_string(rho.size()) +
                                " reflectances for " + std::to_string(scene.objects.size()) + " objects");
  // Roots: each convex planar quadrilateral whole, each triangle of any other
  // polygon (core/render/mesh.h's meshing with no size limit).
  MeshOptions whole;
  whole.element_size = std::numeric_limits<double>::max() / 4;
  whole.cluster = false;
  const Mesh top = BuildMesh(scene, whole);
  double emitted = 0, area = 0;
  for (const Element& e : top.elements) {
    HierarchicalNode node;
    node.geometry = e;
    node.rho = rho[e.object];
    const Polygon& polygon = scene.objects[e.object].polygons[e.polygon];
    if (scene.PolygonEmits(polygon)) node.E = M_PI * (Ke ? (*Ke)[e.object] : scene.MaterialOf(polygon)->Ke);
    node.B = node.E;
    emitted += node.E.maxCoeff() * e.area;
    area += e.area;
    polygon_roots_[{e.object, e.polygon}].push_back(int(nodes_.size()));
    roots_.push_back(int(nodes_.size()));
    nodes_.push_back(std::move(node));
  }
  min_area_ = options.min_area > 0 ? options.min_area : std::pow(scene.Bounds().sizes().maxCoeff() / 64, 2);
  // With nothing emitting every B is 0 and no link needs refining.
  floor_ = area > 0 ? options.min_contribution * emitted / area : 0;
  stats_.roots = int(roots_.size());
  stats_.floor = floor_;
  stats_.min_area = min_area_;

  // Before any link: about half the pairs of a room's roots face each other,
  // each at least one link (twice over, as Guard counts them).
  const double root_links = 0.5 * double(roots_.size()) * double(roots_.size());
  if (2.0 * root_links * sizeof(HierarchicalLink) > options.max_memory_gib * double(1ull << 30))
    throw LimitError("hierarchical radiosity's " + std::to_string(roots_.size()) +
                         " roots (the model's polygons and triangles) need some " +
                         Significant(root_links, 3) + " links, more than " +
                         Significant(options.max_memory_gib, 3) + " GiB",
                     "--max-memory raises the limit; merging the model's faces lowers the count");
  for (int p : roots_)
    for (int q : roots_)
      if (p != q) Refine(p, q);

  double largest = 1e-300;
  for (stats_.iterations = 1; stats_.iterations <= options.max_iterations; ++stats_.iterations) {
    double change = 0;
    for (int root : roots_) {
      Gather(root);
      change = std::max(change, PushPull(root, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()));
    }
    largest = 1e-300;
    for (int root : roots_) largest = std::max(largest, nodes_[root].B.maxCoeff());
    stats_.residual = change / largest;
    // Re-refinement with the new B: links whose error now exceeds the
    // threshold are replaced by finer ones.
    int refined = 0;
    const int count = int(nodes_.size());
    for (int p = 0; p < count; ++p) {
      std::vector<HierarchicalLink> keep, redo;
      for (const HierarchicalLink& link : nodes_[p].links)
        (TooCoarse(p, link) && (Splittable(p) || Splittable(link.source)) ? redo : keep).push_back(link);
      if (redo.empty()) continue;
      nodes_[p].links = std::move(keep);
      for (const HierarchicalLink& link : redo) Refine(p, link.source);
      refined += int(redo.size());
    }
    stats_.refined += refined;
    if (progress && !progress(double(stats_.iterations) / options.max_iterations)) throw Cancelled();
    if (refined == 0 && stats_.residual <= options.tolerance) break;
  }
  stats_.iterations = std::min(stats_.iterations, options.max_iterations);
  // Final gather: every leaf's irradiance (all of it and its reflected part)
  // consistent with the final B.
  for (int root : roots_) Gather(root);
  for (int root : roots_) PushPull(root, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  stats_.nodes = int(nodes_.size());
  for (const HierarchicalNode& node : nodes_) {
    stats_.leaves += node.Leaf();
    stats_.links += int(node.links.size());
  }
}

bool HierarchicalRadiosity::Splittable(int node) const { return nodes_[node].geometry.area > min_area_; }

// Some part of each is in front of the other (else no light can pass).
bool HierarchicalRadiosity::Reachable(int p, int q) const {
  auto in_front = [](const Element& of, const Element& plane) {
    const double tolerance = 1e-7 * std::sqrt(plane.area);
    for (int c = 0; c < of.corners; ++c)
      if ((of.v[c] - plane.centroid).dot(plane.normal) > tolerance) return true;
    return false;
  };
  const Element &a = nodes_[p].geometry, &b = nodes_[q].geometry;
  return in_front(b, a) && in_front(a, b);
}

// The link's form factor: the point-to-polygon closed form at p's quadrature
// points (their mean approximates F_pq = 1/A_p int_p F(x, q) dx),
// times the fraction of v^2 rays from points of p to points of q that pass.
HierarchicalLink HierarchicalRadiosity::EstimateLink(int p, int q) const {
  const Element &receiver = nodes_[p].geometry, &source = nodes_[q].geometry;
  HierarchicalLink link;
  link.source = q;
  double sum = 0, low = std::numeric_limits<double>::infinity(), high = 0;
  auto at = [&](const Eigen::Vector3d& x) {
    const double f = PointToPolygonFormFactor(x, receiver.normal, source.v.data(), source.corners);
    low = std::min(low, f);
    high = std::max(high, f);
    return f;
  };
  const std::vector<Eigen::Vector3d> points = QuadraturePoints(receiver);
  for (const Eigen::Vector3d& x : points) sum += at(x);
  // The corners too, for the spread only: points placed symmetrically about
  // a source can agree where the kernel varies (a floor under the ceiling:
  // the same F at all four Gauss points, 0.15 at the corners).
  for (int c = 0; c < receiver.corners; ++c) at(receiver.v[c]);
  double unoccluded = sum / points.size();
  if (low <= 0 && high > 0) {
    // A horizon: part of p is behind q's plane (or q behind p's). The
    // integrand is cut there and the Gauss points may all fall on one side
    // (a floor's four behind a block's side that its edge sees): the mean
    // over 4 x 4 stratified points instead.
    const std::vector<Eigen::Vector3d> dense = receiver.Points(4);
    sum = 0;
    for (const Eigen::Vector3d& x : dense) sum += at(x);
    unoccluded = sum / dense.size();
  }
  link.spread = float(high - low);
  if (occluders_ && unoccluded > 0) {
    const int v = options_.visibility_samples;
    // Each receiver point aims at a different source point, varied by the pair.
    link.visible = float(PairVisibility(*occluders_, receiver.Points(v), receiver.normal, source.Points(v),
                                        (p * 7 + q * 13) % (v * v)));
  }
  link.unoccluded = float(unoccluded);
  link.F = float(unoccluded * link.visible);
  return link;
}

double HierarchicalRadiosity::Error(int p, const HierarchicalLink& link) const {
  const HierarchicalNode &receiver = nodes_[p], &source = nodes_[link.source];
  const double b = source.B.maxCoeff();
  double variation = 0;  // B across the source's children
  if (!source.Leaf())
    for (int c : source.children)
      variation = std::max(variation, (nodes_[c].B - source.B).cwiseAbs().maxCoeff());
  // Every ray blocked counts as a shadow too: v^2 rays between large
  // elements all blocked do not make them hidden from each other (taking
  // them so lost 11% of the Cornell floor's light).
  const double shadow = link.visible < 1 ? b * link.unoccluded : 0;
  return receiver.rho.maxCoeff() * (b * link.spread + shadow + link.F * variation);
}

// The BF criterion, relative: the link's error against epsilon x what it
// carries, rho_p B_q F (unoccluded; or the spread where that is larger: a
// receiver cut by the source's plane, whose quadrature points may all lie
// behind it), or the floor where it carries less. Relative, so that the
// errors of a leaf's many links (its own and its ancestors', often of one
// sign: a corner sees less of every source than its element's mean) sum to
// at most epsilon of its reflected radiosity.
bool HierarchicalRadiosity::TooCoarse(int p, const HierarchicalLink& link) const {
  const double carried = nodes_[p].rho.maxCoeff() * nodes_[link.source].B.maxCoeff() *
                         std::max(double(link.unoccluded), double(link.spread));
  return Error(p, link) > options_.epsilon * std::max(carried, floor_);
}

void HierarchicalRadiosity::Subdivide(int node) {
  if (!nodes_[node].Leaf()) return;
  const Element g = nodes_[node].geometry;
  std::array<Element, 4> children;
  if (g.corners == 4) {
    const Eigen::Vector3d m01 = (g.v[0] + g.v[1]) / 2, m12 = (g.v[1] + g.v[2]) / 2,
                          m23 = (g.v[2] + g.v[3]) / 2, m30 = (g.v[3] + g.v[0]) / 2,
                          c = (g.v[0] + g.v[1] + g.v[2] + g.v[3]) / 4;
    children = {Child(g, {g.v[0], m01, c, m30}, 4), Child(g, {m01, g.v[1], m12, c}, 4),
                Child(g, {c, m12, g.v[2], m23}, 4), Child(g, {m30, c, m23, g.v[3]}, 4)};
  } else {
    const Eigen::Vector3d m01 = (g.v[0] + g.v[1]) / 2, m12 = (g.v[1] + g.v[2]) / 2,
                          m20 = (g.v[2] + g.v[0]) / 2, zero = Eigen::Vector3d::Zero();
    children = {Child(g, {g.v[0], m01, m20, zero}, 3), Child(g, {m01, g.v[1], m12, zero}, 3),
                Child(g, {m20, m12, g.v[2], zero}, 3), Child(g, {m01, m12, m20, zero}, 3)};
  }
  for (int k = 0; k < 4; ++k) {
    HierarchicalNode child;
    child.geometry = children[k];
    child.parent = node;
    child.rho = nodes_[node].rho;
    child.E = nodes_[node].E;
    child.B = nodes_[node].B;
    nodes_[node].children[k] = int(nodes_.size());
    nodes_.push_back(std::move(child));
  }
}

// A link of zero form factor is kept while some of p might see q (a spread:
// the wall's corner sees the block's face, its Gauss points behind that
// face do not; or rays all blocked between elements that face each other),
// to be refined once q has radiosity.
void HierarchicalRadiosity::Link(int p, int q, const HierarchicalLink& link) {
  if (link.unoccluded > 0 || link.spread > 0) nodes_[p].links.push_back(link), ++links_made_;
}

void HierarchicalRadiosity::Guard() {
  if (++steps_ % 4096 != 0) return;
  // Links made (an upper bound on those held: re-refinement drops some),
  // twice over for the slack of the nodes' growing link vectors.
  const double bytes =
      double(nodes_.size()) * sizeof(HierarchicalNode) + 2.0 * double(links_made_) * sizeof(HierarchicalLink);
  if (bytes > options_.max_memory_gib * double(1ull << 30))
    throw LimitError("hierarchical refinement made " + std::to_string(nodes_.size()) + " nodes and " +
                         std::to_string(links_made_) + " links, more than " +
                         Significant(options_.max_memory_gib, 3) + " GiB",
                     "--max-memory raises the limit, a larger --epsilon refines less");
  if (progress_ && !progress_(double(stats_.iterations) / options_.max_iterations)) throw Cancelled();
}

// HSA's Refine: link p <- q when its error is small enough or neither may be
// subdivided, else subdivide the larger and refine its children's links.
void HierarchicalRadiosity::Refine(int p, int q) {
  Guard();
  if (!Reachable(p, q)) return;
  const HierarchicalLink link = EstimateLink(p, q);
  if (!TooCoarse(p, link)) return Link(p, q, link);
  const bool split_p = Splittable(p), split_q = Splittable(q);
  if (!split_p && !split_q) return Link(p, q, link);
  if (split_p && (!split_q || nodes_[p].geometry.area >= nodes_[q].geometry.area)) {
    Subdivide(p);
    for (int k = 0; k < 4; ++k) Refine(nodes_[p].children[k], q);
  } else {
    Subdivide(q);
    for (int k = 0; k < 4; ++k) Refine(p, nodes_[q].children[k]);
  }
}

// Each node of the tree gathers along its own links.
void HierarchicalRadiosity::Gather(int node) {
  HierarchicalNode& n = nodes_[node];
  n.H_own.setZero();
  n.H_own_indirect.setZero();
  for (const HierarchicalLink& link : n.links) {
    const HierarchicalNode& q = nodes_[link.source];
    n.H_own += double(link.F) * q.B;
    n.H_own_indirect += double(link.F) * (q.B - q.E);
  }
  n.gathered = n.rho.cwiseProduct(n.H_own);
  if (!n.Leaf())
    for (int c : n.children) Gather(c);
}

// Push: a leaf's irradiance is its own links' and its ancestors'; its B is
// E + rho H. Pull: an inner node's B (and H) is its children's area mean.
// Returns the largest change of a leaf's B.
double HierarchicalRadiosity::PushPull(int node, const Eigen::Vector3d& down,
                                       const Eigen::Vector3d& down_indirect) {
  HierarchicalNode& n = nodes_[node];
  const Eigen::Vector3d H = down + n.H_own, H_indirect = down_indirect + n.H_own_indirect;
  Eigen::Vector3d B;
  double change = 0;
  if (n.Leaf()) {
    n.H = H;
    n.H_indirect = H_indirect;
    B = n.E + n.rho.cwiseProduct(H);
    change = (B - n.B).cwiseAbs().maxCoeff();
  } else {
    B.setZero();
    n.H.setZero();
    n.H_indirect.setZero();
    for (int c : n.children) {
      change = std::max(change, PushPull(c, H, H_indirect));
      const HierarchicalNode& child = nodes_[c];
      const double w = child.geometry.area / n.geometry.area;
      B += w * child.B;
      n.H += w * child.H;
      n.H_indirect += w * child.H_indirect;
    }
  }
  n.unshot = B - n.B;  // (a deque's references survive insertions; none happen here anyway)
  n.B = B;
  return change;
}

int HierarchicalRadiosity::LeafAt(int object, int polygon, const Eigen::Vector3d& x) const {
  const auto it = polygon_roots_.find({object, polygon});
  if (it == polygon_roots_.end()) return -1;
  auto best_of = [&](auto begin, auto end) {
    int best = -1;
    double best_score = -std::numeric_limits<double>::infinity();
    for (auto i = begin; i != end; ++i) {
      const double score = InsideScore(nodes_[*i].geometry, x);
      if (score > best_score) best_score = score, best = *i;
    }
    return best;
  };
  int node = best_of(it->second.begin(), it->second.end());
  while (!nodes_[node].Leaf()) node = best_of(nodes_[node].children.begin(), nodes_[node].children.end());
  return node;
}

std::vector<Eigen::Vector3d> HierarchicalRadiosity::SampleMesh(const Mesh& mesh, Quantity quantity,
                                                               int k) const {
  std::vector<Eigen::Vector3d> out(mesh.elements.size(), Eigen::Vector3d::Zero());
  for (size_t i = 0; i < mesh.elements.size(); ++i) {
    const Element& e = mesh.elements[i];
    const std::vector<Eigen::Vector3d> points = e.Points(k);
    for (const Eigen::Vector3d& x : points) {
      const int leaf = LeafAt(e.object, e.polygon, x);
      if (leaf < 0) continue;
      const HierarchicalNode& n = nodes_[leaf];
      out[i] += quantity == Quantity::kRadiosity    ? n.B
                : quantity == Quantity::kIrradiance ? n.H
                                                    : n.H_indirect;
    }
    out[i] /= double(points.size());
  }
  return out;
}

std::vector<Eigen::Vector3d> HierarchicalRadiosity::GatherIndirect(const Mesh& mesh,
                                                                   const RayCaster* occluders,
                                                                   int visibility_samples) const {
  std::vector<Eigen::Vector3d> out(mesh.elements.size(), Eigen::Vector3d::Zero());
  const int v = visibility_samples;
  tbb::parallel_for(0, int(mesh.elements.size()), [&](int i) {
    const Element& e = mesh.elements[i];
    const std::vector<Eigen::Vector3d> origins = e.Points(v);
    Eigen::Vector3d h = Eigen::Vector3d::Zero();
    for (int a = LeafAt(e.object, e.polygon, e.centroid); a >= 0; a = nodes_[a].parent)
      for (const HierarchicalLink& link : nodes_[a].links) {
        const HierarchicalNode& q = nodes_[link.source];
        const Eigen::Vector3d reflected = q.B - q.E;
        if (!(reflected.maxCoeff() > 0)) continue;
        const double f =
            PointToPolygonFormFactor(e.centroid, e.normal, q.geometry.v.data(), q.geometry.corners);
        if (f <= 0) continue;
        const double visible = occluders ? PairVisibility(*occluders, origins, e.normal, q.geometry.Points(v),
                                                          (i + link.source) % (v * v))
                                         : 1.0;
        h += f * visible * reflected;
      }
    out[i] = h;
  });
  return out;
}

}  // namespace lumiere
