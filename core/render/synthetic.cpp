#include "core/render/synthetic.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>

#include "core/base/error.h"
#include "core/geometry/raycaster.h"
#include "core/geometry/surfaces.h"
#include "core/render/form_factor.h"
#include "core/render/index_map.h"

namespace lumiere {

void SyntheticOptions::Check() const {
  if (emitter_samples < 1 || emitter_samples > 16)
    throw std::invalid_argument("emitter samples must be 1 to 16");
}

struct SurfaceTracer::EmitterPolygon {
  int slot;
  std::vector<Eigen::Vector3d> loop;
  std::vector<Eigen::Vector3d> samples;
  OccluderPlanes::Sides sides;  // the samples' sides of the occluders' planes
};

SurfaceTracer::SurfaceTracer(const Scene& scene, const TagSet* tags, const RadiositySystem& system,
                             const SyntheticOptions& options)
    : SurfaceTracer(scene, tags, system.mesh(), options) {}

SurfaceTracer::SurfaceTracer(const Scene& scene, const TagSet* tags, const Mesh& mesh,
                             const SyntheticOptions& options)
    : mesh_(mesh) {
  options.Check();
  // Visibility against the elements themselves (the hit names the element)
  // and the tag papers; shadows against the scene and the papers.
  const std::vector<ExtraSurface> papers = tags ? TagPapers(*tags) : std::vector<ExtraSurface>{};
  std::vector<RayCaster::Tri> tris;
  const int n = int(mesh.elements.size());
  for (int i = 0; i < n; ++i) {
    const Element& e = mesh.elements[i];
    if (e.Cluster()) {  // its faces, not its proxy
      for (const ClusterFace& f : e.faces) {
        tris.push_back({{f.v[0].cast<double>(), f.v[1].cast<double>(), f.v[2].cast<double>()}, i});
        tri_vertices_.push_back(f.vertex);
      }
      continue;
    }
    tris.push_back({{e.v[0], e.v[1], e.v[2]}, i});
    tri_vertices_.push_back({e.vertex[0], e.vertex[1], e.vertex[2]});
    if (e.corners == 4) {
      tris.push_back({{e.v[0], e.v[2], e.v[3]}, i});
      tri_vertices_.push_back({e.vertex[0], e.vertex[2], e.vertex[3]});
    }
  }
  for (size_t p = 0; p < papers.size(); ++p)
    for (const auto& t : TriangulateLoop(papers[p].loop))
      tris.push_back({{papers[p].loop[t[0]], papers[p].loop[t[1]], papers[p].loop[t[2]]}, n + int(p)});
  surfaces_ = std::make_unique<RayCaster>(std::move(tris), n + int(papers.size()));
  ShadingFaces(scene);
  shadows_ = std::make_unique<RayCaster>(scene, papers);
  planes_ = std::make_unique<OccluderPlanes>(*shadows_);
  emits_.assign(scene.objects.size(), 0);
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    if (!scene.ObjectEmits(scene.objects[o])) continue;
    emits_[o] = 1;
    emitters_.push_back(int(o));
    for (size_t p = 0; p < scene.objects[o].polygons.size(); ++p) {
      const Polygon& polygon = scene.objects[o].polygons[p];
      if (!scene.PolygonEmits(polygon)) continue;
      EmitterPolygon ep;
      ep.slot = int(emitters_.size()) - 1;
      for (int i : polygon.position) ep.loop.push_back(scene.positions[i]);
      for (const Triangle& t : scene.objects[o].triangles)
        if (t.polygon == int(p)) {
          const double area = 0.5 * (scene.positions[t.v[1]] - scene.positions[t.v[0]])
                                        .cross(scene.positions[t.v[2]] - scene.positions[t.v[0]])
                                        .norm();
          // Samples in proportion to the triangle's share of the polygon.
          const int k =
              std::max(1, int(std::lround(options.emitter_samples * std::sqrt(area / polygon.area))));
          for (const auto& s :
               TrianglePoints({scene.positions[t.v[0]], scene.positions[t.v[1]], scene.positions[t.v[2]]}, k))
            ep.samples.push_back(s);
        }
      ep.sides = planes_->Classify(ep.samples);
      polygons_.push_back(std::move(ep));
    }
  }
}

SurfaceTracer::~SurfaceTracer() = default;

void SurfaceTracer::ShadingFaces(const Scene& scene) {
  std::vector<ShadingFace> computed;
  if (scene.shading_faces.empty()) computed = CornerNormalFaces(scene);
  const std::vector<ShadingFace>& faces = scene.shading_faces.empty() ? computed : scene.shading_faces;
  if (faces.empty()) return;
  std::vector<RayCaster::Tri> tris;
  for (const ShadingFace& f : faces) {
    tris.push_back(
        {{scene.positions[f.position[0]], scene.positions[f.position[1]], scene.positions[f.position[2]]},
         f.object});
    std::array<Eigen::Vector3f, 3> n;
    for (int c = 0; c < 3; ++c) n[c] = scene.normals[f.normal[c]].normalized().cast<float>();
    shading_normals_.push_back(n);
  }
  shading_ = std::make_unique<RayCaster>(std::move(tris), int(scene.objects.size()));
}

Eigen::Vector3d SurfaceTracer::ShadingNormal(int object, const Eigen::Vector3d& origin,
                                             const Eigen::Vector3d& d, double t,
                                             const Eigen::Vector3d& flat) const {
  if (!shading_) return flat;
  // A face as read lies within kNearPlanarDistance of the element (the
  // flattening of a merge): that far along the normal, farther along a
  // slanting ray.
  const double reach = (kNearPlanarDistance + 1e-4) / std::max(std::abs(d.dot(flat)), 0.05);
  const auto hit = shading_->Intersect(origin, d, std::max(0.0, t - reach), t + reach);
  if (!hit || hit->surface != object) return flat;
  const std::array<Eigen::Vector3f, 3>& n = shading_normals_[hit->triangle];
  const double u = hit->barycentric.x(), v = hit->barycentric.y();
  const Eigen::Vector3d normal = ((1 - u - v) * n[0] + u * n[1] + v * n[2]).cast<double>();
  // A normal that turns away from the face, or none, leaves it flat.
  return normal.norm() > 0 && normal.dot(flat) > 0 ? Eigen::Vector3d(normal.normalized()) : flat;
}

PixelGeometry SurfaceTracer::Allocate(int width, int height) const {
  PixelGeometry g;
  g.width = width;
  g.height = height;
  const size_t count = size_t(width) * height;
  g.element.assign(count, -1);
  g.vertex.assign(count, {0, 0, 0});
  g.weight.assign(count, {0, 0});
  g.object.assign(count, -1);
  g.front.assign(count, 0);
  g.emitters = emitters_;
  g.g.assign(count * emitters_.size(), 0.0f);
  return g;
}

namespace {

// The first hit at or past `hit` that is not a tag's paper (surfaces past
// the mesh's `elements`): the element a paper lies on.
std::optional<RayHit> PastPapers(const RayCaster& caster, int elements, const Eigen::Vector3d& origin,
                                 const Eigen::Vector3d& d, std::optional<RayHit> hit) {
  while (hit && hit->surface >= elements) hit = caster.Intersect(origin, d, hit->t + 1e-6);
  return hit;
}

}  // namespace

std::optional<SurfaceHit> SurfaceTracer::Trace(const Eigen::Vector3d& origin, const Eigen::Vector3d& d,
                                               double t_near, PixelGeometry* g, size_t i) const {
  const int n = int(mesh_.elements.size());
  const Mesh& mesh = mesh_;
  const auto hit = surfaces_->Intersect(origin, d, t_near);
  if (!hit) return std::nullopt;
  auto surface = hit;
  if (hit->surface >= n) {
    // A tag's paper: lit as the surface it lies on, found past it.
    surface = PastPapers(*surfaces_, n, origin, d, hit);
    g->object[i] = -2;
    g->front[i] = hit->front;
    if (!surface || !hit->front) return std::nullopt;
    g->element[i] = surface->surface;
  } else {
    g->element[i] = hit->surface;
    g->object[i] = mesh.elements[hit->surface].object;
    g->front[i] = hit->front;
    if (!hit->front) return std::nullopt;
  }
  const Element& e = mesh.elements[surface->surface];
  const double u = surface->barycentric.x(), v = surface->barycentric.y();
  g->vertex[i] = tri_vertices_[surface->triangle];
  g->weight[i] = {float(u), float(v)};
  // The face's own normal (a polygon's element lies in its plane; a
  // cluster's proxy does not).
  const Eigen::Vector3d flat = e.Cluster() ? surface->normal : e.normal;
  const Eigen::Vector3d point = origin + hit->t * d + 1e-5 * flat;
  // Direct light by the shading normal, as a smooth-shaded face is lit.
  const Eigen::Vector3d normal = ShadingNormal(e.object, origin, d, surface->t, flat);
  const size_t slots = emitters_.size();
  std::optional<OccluderPlanes::Sides> sides;  // the point's, once a polygon is seen
  for (const EmitterPolygon& ep : polygons_) {
    const double f = PointToPolygonFormFactor(point, normal, ep.loop);
    if (f <= 0) continue;
    if (!sides) sides = planes_->Classify({point});
    // Rays only where an occluder can come between (the same visibility: raycaster.h).
    const bool may_occlude = planes_->MayOcclude(*sides, ep.sides);
    double visible;
    if (normal != flat)
      visible = ShadedVisibility(may_occlude ? shadows_.get() : nullptr, point, normal, flat, ep.samples);
    else
      visible = may_occlude ? Visibility(*shadows_, point, normal, ep.samples, 1e-4)
                            : UnoccludedVisibility(point, normal, ep.samples);
    g->g[i * slots + ep.slot] += float(f * visible);
  }
  return SurfaceHit{point, normal, flat};
}

std::optional<SurfaceHit> SurfaceTracer::Shade(const Eigen::Vector3d& origin, const Eigen::Vector3d& d,
                                               double t_near) const {
  const auto hit = surfaces_->Intersect(origin, d, t_near);
  if (!hit || !hit->front) return std::nullopt;
  const Eigen::Vector3d point = origin + hit->t * d + 1e-5 * hit->normal;
  if (hit->surface >= int(mesh_.elements.size())) return SurfaceHit{point, hit->normal, hit->normal};
  return SurfaceHit{point, ShadingNormal(mesh_.elements[hit->surface].object, origin, d, hit->t, hit->normal),
                    hit->normal};
}

PixelGeometry ComputePixelGeometry(const Scene& scene, const TagSet* tags, const RadiositySystem& system,
                                   const Camera& camera, const Rigid3d& cam_from_world,
                                   const SyntheticOptions& options, const Progress& progress) {
  const SurfaceTracer tracer(scene, tags, system, options);
  return tracer.TraceCamera(camera, cam_from_world, progress);
}

int SurfaceTracer::ElementAlong(const Eigen::Vector3d& origin, const Eigen::Vector3d& d,
                                double t_near) const {
  const auto hit = surfaces_->Intersect(origin, d, t_near);
  if (!hit || !hit->front) return -1;
  const auto element = PastPapers(*surfaces_, int(mesh_.elements.size()), origin, d, hit);
  return element && element->front ? element->surface : -1;
}

PixelGeometry SurfaceTracer::TraceCamera(const Camera& camera, const Rigid3d& cam_from_world,
                                         const Progress& progress) const {
  PixelGeometry g = Allocate(camera.width, camera.height);
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  std::atomic<int> rows{0};
  std::atomic<bool> cancelled{false};
  tbb::parallel_for(0, g.height, [&](int y) {
    if (cancelled) return;
    for (int x = 0; x < g.width; ++x) {
      const auto ray = camera.Unproject({double(x), double(y)});
      if (!ray) continue;
      Trace(world_from_cam.t, world_from_cam.R * ray->normalized(), 0.0, &g, size_t(y) * g.width + x);
    }
    if (progress && (++rows % 16 == 0) && !progress(double(rows) / g.height)) cancelled = true;
  });
  if (cancelled) throw Cancelled();
  return g;
}

std::vector<Eigen::Vector3d> IndirectIrradiance(const RadiositySystem& system,
                                                const RadiositySolution& solution,
                                                const std::vector<Eigen::Vector3d>& emission) {
  const int n = system.size();
  std::vector<Eigen::Vector3d> reflected(n);
  for (int j = 0; j < n; ++j) reflected[j] = solution.B[j] - emission[j];
  std::vector<Eigen::Vector3d> h(n, Eigen::Vector3d::Zero());
  tbb::parallel_for(0, n, [&](int i) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int j = 0; j < n; ++j) sum += double(system.F(i, j)) * reflected[j];
    h[i] = sum;
  });
  return h;
}

std::vector<Eigen::Vector3d> VertexValues(const Mesh& mesh, const std::vector<Eigen::Vector3d>& per_element) {
  std::vector<Eigen::Vector3d> sum(mesh.vertex_count, Eigen::Vector3d::Zero());
  std::vector<double> weight(mesh.vertex_count, 0.0);
  for (size_t i = 0; i < mesh.elements.size(); ++i)
    ForEachVertexWeight(mesh.elements[i], [&](int vertex, double w) {
      sum[vertex] += w * per_element[i];
      weight[vertex] += w;
    });
  for (int v = 0; v < mesh.vertex_count; ++v)
    if (weight[v] > 0) sum[v] /= weight[v];
  return sum;
}

std::vector<Eigen::Vector3f> PixelIrradiance(const PixelGeometry& geometry,
                                             const std::vector<Eigen::Vector3d>& indirect,
                                             const std::vector<Eigen::Vector3d>& Ke) {
  const size_t pixels = geometry.element.size(), slots = geometry.emitters.size();
  std::vector<Eigen::Vector3f> h(pixels, Eigen::Vector3f::Zero());
  for (size_t i = 0; i < pixels; ++i) {
    const int e = geometry.element[i];
    if (e < 0 || !geometry.front[i]) continue;
    // (A tag paper's element is the one it lies on.)
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    const double u = geometry.weight[i][0], v = geometry.weight[i][1];
    sum += (1 - u - v) * indirect[geometry.vertex[i][0]] + u * indirect[geometry.vertex[i][1]] +
           v * indirect[geometry.vertex[i][2]];
    for (size_t s = 0; s < slots; ++s)
      sum += M_PI * double(geometry.g[i * slots + s]) * Ke[geometry.emitters[s]];
    h[i] = sum.cast<float>();
  }
  return h;
}

Image RenderSynthetic(const Scene& scene, const TagSet* tags, const RadiositySystem& system,
                      const PixelGeometry& geometry, const std::vector<Eigen::Vector3f>& irradiance,
                      const std::vector<Eigen::Vector3d>& rho, const std::vector<Eigen::Vector3d>& Ke,
                      bool emission) {
  return RenderSynthetic(scene, tags, system.mesh(), geometry, irradiance, rho, Ke, emission);
}

Image RenderSynthetic(const Scene& scene, const TagSet* tags, const Mesh& mesh, const PixelGeometry& geometry,
                      const std::vector<Eigen::Vector3f>& irradiance, const std::vector<Eigen::Vector3d>& rho,
                      const std::vector<Eigen::Vector3d>& Ke, bool emission) {
  Image image(geometry.width, geometry.height, 3);
  // Half of a tag's cells are black, on average.
  const double paper =
      tags && tags->paper_albedo ? (tags->paper_albedo->white + tags->paper_albedo->black) / 2 : 0.5;
  for (size_t i = 0; i < geometry.element.size(); ++i) {
    const int o = geometry.object[i], e = geometry.element[i];
    if (o == -1 || e < 0 || !geometry.front[i]) continue;
    Eigen::Vector3d L;
    if (o == -2) {
      L = paper * irradiance[i].cast<double>() / M_PI;
    } else {
      L = rho[o].cwiseProduct(irradiance[i].cast<double>()) / M_PI;
      const Polygon& polygon = scene.objects[o].polygons[mesh.elements[e].polygon];
      if (emission && scene.PolygonEmits(polygon)) L += Ke[o];
    }
    for (int c = 0; c < 3; ++c) image.pixels[3 * i + c] = float(L[c]);
  }
  return image;
}

}  // namespace lumiere
