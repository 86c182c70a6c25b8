#include "core/inverse/specular.h"

#include <tbb/parallel_for.h>

#include <array>
#include <optional>
#include <stdexcept>
#include <utility>

#include "core/geometry/raycaster.h"
#include "core/inverse/ward.h"
#include "core/render/form_factor.h"

namespace lumiere {

void SpecularOptions::Check() const {
  if (emitter_samples < 1 || emitter_samples > 32)
    throw std::invalid_argument("specular emitter samples must be 1 to 32");
}

namespace {

struct PrimaryHit {
  Eigen::Vector3d point, normal, view;  // view: unit, towards the camera
  Eigen::Vector3d face;                 // the face's own normal (normal: the shading one)
};

// The surface seen through pixel i's centre (the scene and the tag papers),
// with its shading normal (a smooth-shaded face's interpolated `vn`).
std::optional<PrimaryHit> Primary(const ForwardModel& forward, size_t i) {
  const Camera& camera = forward.camera();
  const auto ray = camera.Unproject({double(i % camera.width), double(i / camera.width)});
  if (!ray) return std::nullopt;
  const Rigid3d world_from_cam = forward.cam_from_world().Inverse();
  const Eigen::Vector3d d = world_from_cam.R * ray->normalized();
  const auto hit = forward.tracer().Shade(world_from_cam.t, d);
  if (!hit) return std::nullopt;
  return PrimaryHit{hit->point, hit->normal, -d, hit->face};
}

Eigen::Vector3d Reflect(const Eigen::Vector3d& view, const Eigen::Vector3d& n) {
  return 2 * view.dot(n) * n - view;
}

// The mirror direction at a hit: about its shading normal, or about the
// face's own where that would send the ray into the face (a shading normal
// leaning away from a grazing view).
Eigen::Vector3d MirrorDirection(const PrimaryHit& hit) {
  const Eigen::Vector3d r = Reflect(hit.view, hit.normal);
  return r.dot(hit.face) > 0 ? r : Reflect(hit.view, hit.face);
}

// Stratified points on every emitting triangle, with their area and normal.
struct EmitterSample {
  Eigen::Vector3d point, normal;
  double area;
  int slot;
};

std::vector<EmitterSample> EmitterSamples(const Scene& scene, const std::vector<int>& emitters, int k) {
  std::vector<EmitterSample> out;
  for (size_t slot = 0; slot < emitters.size(); ++slot) {
    const Object& object = scene.objects[emitters[slot]];
    for (const Triangle& t : object.triangles) {
      if (!scene.PolygonEmits(object.polygons[t.polygon])) continue;
      const Eigen::Vector3d a = scene.positions[t.v[0]], b = scene.positions[t.v[1]],
                            c = scene.positions[t.v[2]];
      const Eigen::Vector3d cross = (b - a).cross(c - a);
      const double area = 0.5 * cross.norm();
      if (area <= 0) continue;
      for (const auto& p : TrianglePoints({a, b, c}, k))
        out.push_back({p, cross.normalized(), area / (k * k), int(slot)});
    }
  }
  return out;
}

}  // namespace

SpecularView ComputeSpecularView(const ForwardModel& forward, const std::vector<size_t>& pixels,
                                 const SpecularOptions& options) {
  options.Check();
  const SurfaceTracer& tracer = forward.tracer();
  SpecularView view;
  const size_t count = pixels.size();
  view.pixels = pixels;
  view.object.assign(count, -1);
  view.view.assign(count, Eigen::Vector3d::Zero());
  view.normal.assign(count, Eigen::Vector3d::Zero());
  view.reflected = tracer.Allocate(int(count), 1);
  const std::vector<EmitterSample> emitters =
      EmitterSamples(forward.scene(), tracer.emitters(), options.emitter_samples);
  // Per entry, the visible emitter samples: (slot, direction, weight).
  struct Sample {
    int slot;
    Eigen::Vector3f direction;
    float weight;
  };
  std::vector<std::vector<Sample>> samples(count);
  tbb::parallel_for(size_t(0), count, [&](size_t k) {
    const size_t i = pixels[k];
    view.object[k] = forward.pixels().object[i];
    const auto hit = Primary(forward, i);
    if (!hit) return;
    view.view[k] = hit->view;
    view.normal[k] = hit->normal;
    tracer.Trace(hit->point, MirrorDirection(*hit), 0.0, &view.reflected, k);
    if (!options.glossy) return;
    for (const EmitterSample& e : emitters) {
      Eigen::Vector3d l = e.point - hit->point;
      const double r = l.norm();
      l /= r;
      const double cos_l = l.dot(hit->normal), cos_e = -l.dot(e.normal);
      // Light from behind the face itself is blocked by it (a shading normal
      // may lean towards it; the shadow ray would step over the face).
      if (cos_l <= 0 || cos_e <= 0 || l.dot(hit->face) <= 0) continue;
      if (tracer.shadows().Occluded(hit->point, l, 1e-4, r - 1e-4)) continue;
      samples[k].push_back({e.slot, l.cast<float>(), float(cos_l * e.area * cos_e / (r * r))});
    }
  });
  view.offset.assign(count + 1, 0);
  for (size_t k = 0; k < count; ++k) view.offset[k + 1] = view.offset[k] + int(samples[k].size());
  view.sample_direction.reserve(view.offset[count]);
  view.sample_slot.reserve(view.offset[count]);
  view.sample_weight.reserve(view.offset[count]);
  for (const auto& entry : samples)
    for (const Sample& s : entry) {
      view.sample_direction.push_back(s.direction);
      view.sample_slot.push_back(s.slot);
      view.sample_weight.push_back(s.weight);
    }
  return view;
}

void AppendSpecularView(SpecularView* to, SpecularView more) {
  if (to->pixels.empty()) {
    *to = std::move(more);
    return;
  }
  if (to->reflected.emitters != more.reflected.emitters)
    throw std::invalid_argument("AppendSpecularView: views of different scenes");
  auto append = [](auto& a, const auto& b) { a.insert(a.end(), b.begin(), b.end()); };
  append(to->pixels, more.pixels);
  append(to->object, more.object);
  append(to->view, more.view);
  append(to->normal, more.normal);
  PixelGeometry& r = to->reflected;
  append(r.element, more.reflected.element);
  append(r.object, more.reflected.object);
  append(r.vertex, more.reflected.vertex);
  append(r.weight, more.reflected.weight);
  append(r.front, more.reflected.front);
  append(r.g, more.reflected.g);
  r.width = int(to->pixels.size());
  const int base = to->offset.back();
  for (size_t k = 1; k < more.offset.size(); ++k) to->offset.push_back(base + more.offset[k]);
  append(to->sample_direction, more.sample_direction);
  append(to->sample_slot, more.sample_slot);
  append(to->sample_weight, more.sample_weight);
}

bool MirrorSeesEmitter(const ForwardModel& forward, size_t pixel) {
  const auto hit = Primary(forward, pixel);
  if (!hit) return false;
  const auto seen = forward.tracer().shadows().Intersect(hit->point, MirrorDirection(*hit));
  const Scene& scene = forward.scene();
  return seen && seen->front && seen->surface < int(scene.objects.size()) &&
         forward.tracer().Emits(seen->surface);
}

std::vector<Eigen::Vector3d> ReflectedRadiance(const ForwardModel& forward, const SpecularView& view,
                                               const ForwardResult& solution,
                                               const std::vector<Eigen::Vector3d>& rho,
                                               const std::vector<Eigen::Vector3d>& Ke) {
  const auto irradiance = PixelIrradiance(view.reflected, solution.indirect_vertex, Ke);
  const Image L =
      RenderSynthetic(forward.scene(), forward.tags(), forward.system(), view.reflected, irradiance, rho, Ke);
  std::vector<Eigen::Vector3d> out(view.pixels.size());
  for (size_t k = 0; k < out.size(); ++k)
    out[k] = {L.pixels[3 * k], L.pixels[3 * k + 1], L.pixels[3 * k + 2]};
  return out;
}

std::vector<std::vector<Eigen::Vector3d>> LobeRadiance(const ForwardModel& forward, const SpecularView& view,
                                                       const std::vector<Eigen::Vector3d>& B,
                                                       const std::vector<double>& alphas, int n,
                                                       const std::vector<size_t>& entries) {
  const SurfaceTracer& tracer = forward.tracer();
  const Mesh& mesh = forward.system().mesh();
  const size_t per = size_t(n) * size_t(n);
  std::vector<std::vector<Eigen::Vector3d>> out(
      alphas.size(), std::vector<Eigen::Vector3d>(entries.size(), Eigen::Vector3d::Zero()));
  tbb::parallel_for(size_t(0), entries.size(), [&](size_t j) {
    const size_t k = entries[j];
    if (view.normal[k].isZero()) return;
    const auto hit = Primary(forward, view.pixels[k]);
    if (!hit) return;
    const WardFrame frame(view.normal[k], view.normal[k].unitOrthogonal());
    const Eigen::Vector3d v = frame.ToLocal(view.view[k]);
    for (size_t a = 0; a < alphas.size(); ++a) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (size_t s = 0; s < per; ++s) {
        const WardSample sample = SampleWard(v, alphas[a], alphas[a], (double(s / size_t(n)) + 0.5) / n,
                                             (double(s % size_t(n)) + 0.5) / n);
        if (sample.pdf <= 0) continue;
        const Eigen::Vector3d l = frame.ToWorld(sample.l);
        if (l.dot(hit->face) <= 0) continue;
        const int e = tracer.ElementAlong(hit->point, l);
        if (e >= 0 && !tracer.Emits(mesh.elements[e].object)) sum += sample.weight * B[e] / M_PI;
      }
      out[a][j] = sum / double(per);
    }
  });
  return out;
}

Eigen::Vector3d GlossyDirect(const SpecularView& view, size_t k, const std::vector<Eigen::Vector3d>& Ke,
                             double ax, double ay, const Eigen::Vector3d& x) {
  const WardFrame frame(view.normal[k], x);
  const Eigen::Vector3d v = frame.ToLocal(view.view[k]);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int s = view.offset[k]; s < view.offset[k + 1]; ++s) {
    const Eigen::Vector3d l = frame.ToLocal(view.sample_direction[s].cast<double>());
    sum += double(view.sample_weight[s]) * WardSpecular(l, v, ax, ay) *
           Ke[view.reflected.emitters[view.sample_slot[s]]];
  }
  return sum;
}

namespace {

// Where the segment from x to y crosses the polygon (planar, any shape;
// crossing-number test in the plane of its two largest normal axes).
std::optional<Eigen::Vector3d> Crossing(const Scene& scene, const Polygon& polygon, const Eigen::Vector3d& x,
                                        const Eigen::Vector3d& y) {
  const Eigen::Vector3d p0 = scene.positions[polygon.position[0]], n = polygon.front;
  const double dx = (x - p0).dot(n), dy = (y - p0).dot(n);
  if (dx * dy >= 0) return std::nullopt;
  const Eigen::Vector3d q = x + (dx / (dx - dy)) * (y - x);
  int drop = 0;
  n.cwiseAbs().maxCoeff(&drop);
  const int u = (drop + 1) % 3, v = (drop + 2) % 3;
  bool inside = false;
  const size_t count = polygon.position.size();
  for (size_t a = 0, b = count - 1; a < count; b = a++) {
    const Eigen::Vector3d& pa = scene.positions[polygon.position[a]];
    const Eigen::Vector3d& pb = scene.positions[polygon.position[b]];
    if ((pa[v] > q[v]) != (pb[v] > q[v]) && q[u] < (pb[u] - pa[u]) * (q[v] - pa[v]) / (pb[v] - pa[v]) + pa[u])
      inside = !inside;
  }
  if (!inside) return std::nullopt;
  return q;
}

// The links of MirrorLight for element i (appended to `source`, `mirror`,
// `factor`).
void MirrorLinks(const Scene& scene, const Mesh& mesh, const RayCaster& caster,
                 const std::vector<int>& mirrors, size_t i, std::vector<int>* source,
                 std::vector<int>* mirror, std::vector<float>* factor) {
  const Element& receiver = mesh.elements[i];
  const Eigen::Vector3d x = receiver.centroid + 1e-5 * receiver.normal;
  for (size_t m = 0; m < mirrors.size(); ++m) {
    if (receiver.object == mirrors[m]) continue;
    for (const Polygon& polygon : scene.objects[mirrors[m]].polygons) {
      const Eigen::Vector3d p0 = scene.positions[polygon.position[0]], nm = polygon.front;
      if ((x - p0).dot(nm) <= 0) continue;  // behind the mirror
      for (size_t j = 0; j < mesh.elements.size(); ++j) {
        const Element& e = mesh.elements[j];
        if (e.object == mirrors[m]) continue;
        const double height = (e.centroid - p0).dot(nm);
        if (height <= 0) continue;  // behind the mirror
        const Eigen::Vector3d image = e.centroid - 2 * height * nm;
        const Eigen::Vector3d image_normal = e.normal - 2 * e.normal.dot(nm) * nm;
        if ((x - image).dot(image_normal) <= 0 || (image - x).dot(receiver.normal) <= 0) continue;
        const auto q = Crossing(scene, polygon, x, image);
        if (!q) continue;
        const Eigen::Vector3d to_q = *q - x, from_q = e.centroid - *q;
        if (caster.Occluded(x, to_q.normalized(), 1e-6, to_q.norm() * (1 - 1e-6))) continue;
        if (caster.Occluded(*q + 1e-6 * nm, from_q.normalized(), 1e-6, from_q.norm() * (1 - 1e-5))) continue;
        // The image polygon, its corners in reverse (a reflection turns the loop).
        std::array<Eigen::Vector3d, 4> corners;
        for (int c = 0; c < e.corners; ++c) {
          const Eigen::Vector3d& v = e.v[e.corners - 1 - c];
          corners[c] = v - 2 * (v - p0).dot(nm) * nm;
        }
        const double f = PointToPolygonFormFactor(x, receiver.normal, corners.data(), e.corners);
        if (!(f > 0)) continue;
        source->push_back(int(j));
        mirror->push_back(int(m));
        factor->push_back(float(f));
      }
    }
  }
}

}  // namespace

MirrorLight ComputeMirrorLight(const ForwardModel& forward, const std::vector<int>& mirrors,
                               int emitter_samples) {
  const Scene& scene = forward.scene();
  const Mesh& mesh = forward.system().mesh();
  const RayCaster& caster = forward.tracer().shadows();
  MirrorLight out;
  out.mirrors = mirrors;
  out.emitters = forward.tracer().emitters();
  const std::vector<EmitterSample> samples = EmitterSamples(scene, out.emitters, emitter_samples);
  const size_t n = mesh.elements.size(), M = mirrors.size(), E = out.emitters.size();
  out.factor.assign(n * M * E, 0.0f);
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    const Element& element = mesh.elements[i];
    const Eigen::Vector3d x = element.centroid + 1e-5 * element.normal;
    for (size_t m = 0; m < M; ++m) {
      if (element.object == mirrors[m]) continue;
      for (const Polygon& polygon : scene.objects[mirrors[m]].polygons) {
        const Eigen::Vector3d p0 = scene.positions[polygon.position[0]], nm = polygon.front;
        if ((x - p0).dot(nm) <= 0) continue;  // behind the mirror
        for (const EmitterSample& e : samples) {
          if ((e.point - p0).dot(nm) <= 0) continue;  // the emitter behind the mirror
          const Eigen::Vector3d image = e.point - 2 * (e.point - p0).dot(nm) * nm;
          const Eigen::Vector3d image_normal = e.normal - 2 * e.normal.dot(nm) * nm;
          Eigen::Vector3d d = image - x;
          const double r = d.norm();
          d /= r;
          const double cos_i = d.dot(element.normal), cos_e = -d.dot(image_normal);
          if (cos_i <= 0 || cos_e <= 0) continue;
          // Seen through this face, not another face of the same object
          // (a curved mirror's faces each mirror the lamp in their own plane:
          // counting every face whose image the object lets through counted
          // a sphere's light many times over).
          const auto q = Crossing(scene, polygon, x, image);
          if (!q) continue;
          if (caster.Occluded(x, d, 1e-6, (*q - x).norm() * (1 - 1e-6))) continue;
          const Eigen::Vector3d on_mirror = *q + 1e-5 * nm;
          const Eigen::Vector3d to_lamp = e.point - on_mirror;
          const double s = to_lamp.norm();
          if (caster.Occluded(on_mirror, to_lamp / s, 1e-4, s - 1e-4)) continue;
          out.factor[(i * M + m) * E + e.slot] += float(e.area * cos_i * cos_e / (r * r));
        }
      }
    }
  });
  // The links, per receiver in parallel, then packed by receiver.
  std::vector<std::vector<int>> source(n), mirror(n);
  std::vector<std::vector<float>> factor(n);
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    MirrorLinks(scene, mesh, caster, mirrors, i, &source[i], &mirror[i], &factor[i]);
  });
  out.link_offset.assign(n + 1, 0);
  for (size_t i = 0; i < n; ++i) {
    out.link_offset[i + 1] = out.link_offset[i] + int(source[i].size());
    out.link_source.insert(out.link_source.end(), source[i].begin(), source[i].end());
    out.link_mirror.insert(out.link_mirror.end(), mirror[i].begin(), mirror[i].end());
    out.link_factor.insert(out.link_factor.end(), factor[i].begin(), factor[i].end());
  }
  return out;
}

ReflectedLinks MirrorLight::Links(const std::vector<Eigen::Vector3d>& rs) const {
  if (rs.size() != mirrors.size())
    throw std::invalid_argument("MirrorLight::Links: one rs per mirror expected");
  ReflectedLinks out;
  out.offset = link_offset;
  out.source = link_source;
  out.weight.resize(link_factor.size());
  for (size_t k = 0; k < link_factor.size(); ++k)
    out.weight[k] = (double(link_factor[k]) * rs[link_mirror[k]]).cast<float>();
  return out;
}

std::vector<Eigen::Vector3d> MirrorLight::Irradiance(const std::vector<Eigen::Vector3d>& rs,
                                                     const std::vector<Eigen::Vector3d>& Ke) const {
  const size_t M = mirrors.size(), E = emitters.size(), n = M * E > 0 ? factor.size() / (M * E) : 0;
  std::vector<Eigen::Vector3d> h(n, Eigen::Vector3d::Zero());
  for (size_t i = 0; i < n; ++i)
    for (size_t m = 0; m < M; ++m)
      for (size_t e = 0; e < E; ++e)
        h[i] += double(factor[(i * M + m) * E + e]) * rs[m].cwiseProduct(Ke[emitters[e]]);
  return h;
}

}  // namespace lumiere
