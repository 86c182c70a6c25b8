#include "core/render/form_factor_rows.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "core/geometry/raycaster.h"
#include "core/render/form_factor.h"
#include "core/render/hemicube.h"
#include "core/render/radiosity.h"

namespace lumiere {
namespace {

// Ray casting (radiosity.h's header comment gives the method).
class RayCastRows : public FormFactorRows {
 public:
  RayCastRows(const Scene& scene, const Mesh& mesh, const RadiosityOptions& options,
              const RayCaster* occluders)
      : mesh_(mesh), options_(options), occluders_(occluders) {
    const int n = int(mesh.elements.size());
    visibility_points_.resize(n);
    visibility_origins_.resize(n);
    receiver_points_.resize(n);
    lit_points_.resize(n);
    emits_.assign(n, 0);
    for (int j = 0; j < n; ++j) {
      const Element& e = mesh.elements[j];
      visibility_points_[j] = e.Points(options.visibility_samples);
      // Origins a little above the receiver, against self-hits.
      for (const auto& p : visibility_points_[j]) visibility_origins_[j].push_back(p + 1e-5 * e.normal);
      receiver_points_[j] = e.Points(options.near_samples);
      lit_points_[j] =
          e.Points(options.emitter_pair_samples > 0 ? options.emitter_pair_samples : options.near_samples);
      emits_[j] = scene.PolygonEmits(scene.objects[e.object].polygons[e.polygon]);
      centroids_.push_back({e.centroid});
    }
    if (!occluders) return;
    // Which pairs no occluder can come between: their rays are not cast
    // (the same visibility, exactly: raycaster.h OccluderPlanes).
    planes_ = std::make_unique<OccluderPlanes>(*occluders);
    origin_sides_.resize(n);
    target_sides_.resize(n);
    lit_origin_sides_.resize(n);
    tbb::parallel_for(0, n, [&](int j) {
      const Element& e = mesh.elements[j];
      origin_sides_[j] = planes_->Classify(visibility_origins_[j]);
      target_sides_[j] = planes_->Classify(visibility_points_[j]);
      std::vector<Eigen::Vector3d> origins;
      for (const auto& p : lit_points_[j]) origins.push_back(p + 1e-5 * e.normal);
      lit_origin_sides_[j] = planes_->Classify(origins);
    });
  }

  void Row(int i, float* row) const override {
    const int n = int(mesh_.elements.size());
    const Element& r = mesh_.elements[i];
    const double size_i = std::sqrt(r.area);
    for (int j = 0; j < n; ++j) {
      row[j] = 0.0f;
      if (j == i) continue;
      const Element& e = mesh_.elements[j];
      const double distance = (e.centroid - r.centroid).norm();
      double f;
      if (emits_[j]) {
        // Direct light varies most across a receiver (penumbrae, grazing
        // light): average form factor and visibility over the receiver points.
        f = 0;
        const bool may_occlude = occluders_ && planes_->MayOcclude(lit_origin_sides_[i], target_sides_[j]);
        for (const auto& p : lit_points_[i]) {
          const double fp = PointToPolygonFormFactor(p, r.normal, e.v.data(), e.corners);
          if (!(fp > 0) || !occluders_)
            f += fp;
          else if (may_occlude)
            f += fp * Visibility(*occluders_, p + 1e-5 * r.normal, r.normal, visibility_points_[j], 1e-4);
          else
            f += fp * UnoccludedVisibility(p + 1e-5 * r.normal, r.normal, visibility_points_[j]);
        }
        row[j] = float(f / lit_points_[i].size());
        continue;
      }
      const bool near = distance < options_.near_factor * (size_i + std::sqrt(e.area));
      if (near) {
        f = 0;
        for (const auto& p : receiver_points_[i])
          f += PointToPolygonFormFactor(p, r.normal, e.v.data(), e.corners);
        f /= receiver_points_[i].size();
      } else {
        const bool far =
            options_.far_factor > 0 && distance > options_.far_factor * std::max(size_i, std::sqrt(e.area));
        if (!far || !Differential(r, e, &f))
          f = PointToPolygonFormFactor(r.centroid, r.normal, e.v.data(), e.corners);
      }
      if (f > 1e-9 && occluders_) f *= PairVisible(i, j, f, near);
      row[j] = float(f);
    }
  }

 private:
  // The differential form factor from receiver r's centroid to source e,
  // where every corner of e is above r's plane and r's centroid in front of
  // e (so that nothing is clipped at either horizon); false elsewhere.
  static bool Differential(const Element& r, const Element& e, double* f) {
    for (int k = 0; k < e.corners; ++k)
      if (!((e.v[k] - r.centroid).dot(r.normal) > 0)) return false;
    const Eigen::Vector3d d = e.centroid - r.centroid;
    const double rr = d.squaredNorm(), ci = d.dot(r.normal), cj = -d.dot(e.normal);
    if (!(cj > 0)) return false;
    *f = ci * cj * e.area / (M_PI * rr * rr);
    return true;
  }

  // The visible fraction of far or near pair i <- j of unoccluded form factor f.
  double PairVisible(int i, int j, double f, bool near) const {
    const Element& r = mesh_.elements[i];
    if (!planes_->MayOcclude(origin_sides_[i], target_sides_[j]))
      return UnoccludedPairVisibility(visibility_origins_[i], r.normal, visibility_points_[j], j);
    if (!near && f < options_.single_ray_below)
      return Visibility(*occluders_, r.centroid + 1e-5 * r.normal, r.normal, centroids_[j], 1e-4);
    return PairVisibility(*occluders_, visibility_origins_[i], r.normal, visibility_points_[j], j, 1e-4);
  }

  const Mesh& mesh_;
  RadiosityOptions options_;
  const RayCaster* occluders_;
  // Receiver points for near pairs and for emitters' pairs.
  std::vector<std::vector<Eigen::Vector3d>> visibility_points_, visibility_origins_, receiver_points_,
      lit_points_, centroids_;
  std::vector<uint8_t> emits_;
  std::unique_ptr<OccluderPlanes> planes_;
  std::vector<OccluderPlanes::Sides> origin_sides_, target_sides_, lit_origin_sides_;
};

// Hemicubes at k^2 stratified points of the receiver (its centroid for
// k = 1), averaged; one hemicube per thread.
class HemicubeRows : public FormFactorRows {
 public:
  HemicubeRows(const Scene& scene, const Mesh& mesh, const RadiosityOptions& options,
               const RayCaster* occluders, HemicubeBuffer buffer)
      : mesh_(mesh),
        options_(options),
        samples_(options.hemicube_samples),
        hemicubes_([cells = options.hemicube_cells, buffer] { return Hemicube(cells, buffer); }) {
    // A cluster is drawn as its faces (its proxy would leave gaps where the
    // surface is: the cells between proxies of a curved object).
    for (const Element& e : mesh.elements)
      for (const ClusterFace& f : e.faces)
        faces_.push_back({f.v[0].cast<double>(), f.v[1].cast<double>(), f.v[2].cast<double>()});
    size_t face = 0;
    for (size_t j = 0; j < mesh.elements.size(); ++j) {
      const Element& e = mesh.elements[j];
      if (e.Cluster())
        for (size_t k = 0; k < e.faces.size(); ++k) polygons_.push_back({faces_[face++].data(), 3, int(j)});
      else
        polygons_.push_back({e.v.data(), e.corners, int(j)});
      receiver_points_.push_back(e.Points(options.near_samples));
      emits_.push_back(scene.PolygonEmits(scene.objects[e.object].polygons[e.polygon]));
    }
    if (occluders) {
      // Only the extra surfaces: the scene's own triangles are the elements.
      for (const RayCaster::Tri& t : occluders->triangles())
        if (t.surface >= int(scene.objects.size())) extra_.push_back(t.v);
      for (const auto& t : extra_) polygons_.push_back({t.data(), 3, -1});
    }
  }

  void Row(int i, float* row) const override {
    const int n = int(mesh_.elements.size());
    const Element& r = mesh_.elements[i];
    thread_local std::vector<double> sum;
    sum.assign(n, 0.0);
    const std::vector<Eigen::Vector3d> points =
        samples_ == 1 ? std::vector<Eigen::Vector3d>{r.centroid} : r.Points(samples_);
    Hemicube& hemicube = hemicubes_.local();
    // Points a little above the receiver, so that its neighbours in the same
    // plane are seen edge-on (zero area), not from behind by rounding.
    for (const auto& p : points)
      hemicube.Accumulate(p + 1e-7 * r.normal, r.normal, polygons_, 1.0 / points.size(), sum.data(), i);
    for (int j = 0; j < n; ++j) row[j] = float(sum[j]);
    row[i] = 0.0f;
    if (!options_.hemicube_near_averaging) return;
    // Near pairs and emitters: the unoccluded form factor averaged over the
    // receiver points (as ray casting does) times the hemicube's visibility,
    // its value over the closed form at the same hemicube points.
    const double size_i = std::sqrt(r.area);
    for (int j = 0; j < n; ++j) {
      const Element& e = mesh_.elements[j];
      if (j == i || !(emits_[j] ||
                      (e.centroid - r.centroid).norm() < options_.near_factor * (size_i + std::sqrt(e.area))))
        continue;
      double at_hemicubes = 0, averaged = 0;
      for (const auto& p : points)
        at_hemicubes += PointToPolygonFormFactor(p, r.normal, e.v.data(), e.corners);
      at_hemicubes /= points.size();
      if (!(at_hemicubes > 1e-6)) continue;  // no visibility estimate: keep the hemicube's value
      for (const auto& p : receiver_points_[i])
        averaged += PointToPolygonFormFactor(p, r.normal, e.v.data(), e.corners);
      averaged /= receiver_points_[i].size();
      row[j] = float(averaged * (sum[j] / at_hemicubes));
    }
  }

 private:
  const Mesh& mesh_;
  RadiosityOptions options_;
  std::vector<std::vector<Eigen::Vector3d>> receiver_points_;
  std::vector<uint8_t> emits_;
  int samples_;
  std::vector<std::array<Eigen::Vector3d, 3>> extra_, faces_;  // (faces_: the clusters')
  std::vector<HemicubePolygon> polygons_;
  mutable tbb::enumerable_thread_specific<Hemicube> hemicubes_;
};

}  // namespace

std::string MethodName(FormFactorMethod method) {
  switch (method) {
    case FormFactorMethod::kRayCast:
      return "raycast";
    case FormFactorMethod::kHemicube:
      return "hemicube";
    case FormFactorMethod::kABuffer:
      return "abuffer";
  }
  return "?";
}

FormFactorMethod ParseFormFactorMethod(const std::string& name) {
  for (FormFactorMethod m :
       {FormFactorMethod::kRayCast, FormFactorMethod::kHemicube, FormFactorMethod::kABuffer})
    if (MethodName(m) == name) return m;
  throw std::invalid_argument("form-factor method must be raycast, hemicube or abuffer, got '" + name + "'");
}

std::unique_ptr<FormFactorRows> MakeFormFactorRows(const Scene& scene, const Mesh& mesh,
                                                   const RadiosityOptions& options,
                                                   const RayCaster* occluders) {
  switch (options.method) {
    case FormFactorMethod::kRayCast:
      return std::make_unique<RayCastRows>(scene, mesh, options, occluders);
    case FormFactorMethod::kHemicube:
      return std::make_unique<HemicubeRows>(scene, mesh, options, occluders, HemicubeBuffer::kZBuffer);
    case FormFactorMethod::kABuffer:
      return std::make_unique<HemicubeRows>(scene, mesh, options, occluders, HemicubeBuffer::kABuffer);
  }
  throw std::invalid_argument("unknown form-factor method");
}

}  // namespace lumiere
