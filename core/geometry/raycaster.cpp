#include "core/geometry/raycaster.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>

namespace lumiere {

struct RayCaster::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
};

namespace {

void ThrowOnError(RTCDevice device, const char* what) {
  const RTCError error = rtcGetDeviceError(device);
  if (error != RTC_ERROR_NONE)
    throw std::runtime_error(std::string("Embree: ") + what + " failed (" + std::to_string(int(error)) + ")");
}

// The ray counters: one per thread, written by its thread only (a relaxed
// load and store, no locked instruction), read by RaysTraced.
struct RayCounters {
  std::mutex mutex;
  std::vector<const std::atomic<uint64_t>*> live;
  uint64_t ended = 0;  // the rays of threads that have ended
};

RayCounters& Counters() {
  static RayCounters* counters =
      new RayCounters;  // never destroyed: threads may end after static destruction
  return *counters;
}

struct ThreadRays {
  std::atomic<uint64_t> count{0};
  ThreadRays() {
    RayCounters& c = Counters();
    const std::lock_guard<std::mutex> lock(c.mutex);
    c.live.push_back(&count);
  }
  ~ThreadRays() {
    RayCounters& c = Counters();
    const std::lock_guard<std::mutex> lock(c.mutex);
    c.ended += count.load(std::memory_order_relaxed);
    c.live.erase(std::find(c.live.begin(), c.live.end(), &count));
  }
};

thread_local ThreadRays thread_rays;

void CountRay() {
  thread_rays.count.store(thread_rays.count.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
}

}  // namespace

uint64_t RayCaster::RaysTraced() {
  RayCounters& c = Counters();
  const std::lock_guard<std::mutex> lock(c.mutex);
  uint64_t total = c.ended;
  for (const std::atomic<uint64_t>* count : c.live) total += count->load(std::memory_order_relaxed);
  return total;
}

RayCaster::RayCaster(const Scene& scene, const std::vector<ExtraSurface>& extra) : impl_(new Impl) {
  for (size_t o = 0; o < scene.objects.size(); ++o)
    for (const Triangle& t : scene.objects[o].triangles)
      triangles_.push_back(
          {{scene.positions[t.v[0]], scene.positions[t.v[1]], scene.positions[t.v[2]]}, int(o)});
  surface_count_ = int(scene.objects.size());
  for (const ExtraSurface& s : extra) {
    for (const auto& t : TriangulateLoop(s.loop))
      triangles_.push_back({{s.loop[t[0]], s.loop[t[1]], s.loop[t[2]]}, surface_count_});
    ++surface_count_;
  }
  Build();
}

RayCaster::RayCaster(std::vector<Tri> triangles, int surface_count)
    : impl_(new Impl), triangles_(std::move(triangles)), surface_count_(surface_count) {
  Build();
}

void RayCaster::Build() {
  // No "threads=N": with TBB tasking Embree would hold a tbb::global_control
  // max_allowed_parallelism of N for the whole process while the device lives,
  // which made every tbb::parallel_for in lumiere run on one thread.
  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device) throw std::runtime_error("Embree: cannot create a device");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  if (!triangles_.empty()) {
    RTCGeometry geometry = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3 * triangles_.size()));
    auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), triangles_.size()));
    ThrowOnError(impl_->device, "allocating the geometry");
    for (size_t i = 0; i < triangles_.size(); ++i) {
      for (int k = 0; k < 3; ++k) {
        for (int c = 0; c < 3; ++c) vertices[(3 * i + k) * 3 + c] = float(triangles_[i].v[k][c]);
        indices[3 * i + k] = unsigned(3 * i + k);
      }
    }
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(impl_->scene, geometry);
    rtcReleaseGeometry(geometry);
  }
  rtcCommitScene(impl_->scene);
  ThrowOnError(impl_->device, "building the scene");
}

RayCaster::~RayCaster() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

std::optional<RayHit> RayCaster::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                           double t_near, double t_far) const {
  const Eigen::Vector3d d = direction.normalized();
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = float(origin.x()), rh.ray.org_y = float(origin.y()), rh.ray.org_z = float(origin.z());
  rh.ray.dir_x = float(d.x()), rh.ray.dir_y = float(d.y()), rh.ray.dir_z = float(d.z());
  rh.ray.tnear = float(t_near);
  rh.ray.tfar = float(std::min(t_far, double(std::numeric_limits<float>::max())));
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.ray.time = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  CountRay();
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  RayHit hit;
  hit.t = rh.ray.tfar;
  hit.triangle = int(rh.hit.primID);
  const Tri& tri = triangles_[hit.triangle];
  hit.surface = tri.surface;
  hit.normal = (tri.v[1] - tri.v[0]).cross(tri.v[2] - tri.v[0]).normalized();
  hit.front = hit.normal.dot(d) < 0;
  hit.barycentric = {rh.hit.u, rh.hit.v};
  return hit;
}

bool RayCaster::Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_near,
                         double t_far) const {
  const Eigen::Vector3d d = direction.normalized();
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  ray.org_x = float(origin.x()), ray.org_y = float(origin.y()), ray.org_z = float(origin.z());
  ray.dir_x = float(d.x()), ray.dir_y = float(d.y()), ray.dir_z = float(d.z());
  ray.tnear = float(t_near);
  ray.tfar = float(t_far);
  ray.mask = 0xFFFFFFFFu;
  ray.flags = 0;
  ray.time = 0;
  rtcOccluded1(impl_->scene, &context, &ray);
  CountRay();
  return ray.tfar < 0;  // Embree sets tfar to -inf on a hit
}

OccluderPlanes::OccluderPlanes(const RayCaster& caster) {
  const auto& triangles = caster.triangles();
  enabled_ = triangles.size() <= kMaxTriangles;
  if (!enabled_) return;
  words_ = (triangles.size() + 63) / 64;
  for (const RayCaster::Tri& t : triangles) {
    const Eigen::Vector3d n = (t.v[1] - t.v[0]).cross(t.v[2] - t.v[0]);
    const double length = n.norm();
    // A degenerate triangle has no plane: Embree cannot hit it either.
    normal_.push_back(length > 0 ? Eigen::Vector3d(n / length) : Eigen::Vector3d::Zero());
    offset_.push_back(length > 0 ? normal_.back().dot(t.v[0]) : 0.0);
    Eigen::AlignedBox3d box;
    for (const auto& v : t.v) box.extend(v);
    // A margin for the rays' float coordinates.
    box_.push_back(Eigen::AlignedBox3d(box.min().array() - 1e-6, box.max().array() + 1e-6));
    surface_.push_back(t.surface);
  }
  // A triangle's plane supports its surface when no vertex of the surface
  // lies in front of it.
  supporting_.assign(caster.surface_count(), std::vector<uint64_t>(words_, 0));
  for (size_t t = 0; t < triangles.size(); ++t) {
    if (normal_[t].isZero() || surface_[t] < 0 || surface_[t] >= caster.surface_count()) continue;
    bool supports = true;
    for (size_t u = 0; u < triangles.size() && supports; ++u)
      if (surface_[u] == surface_[t])
        for (const auto& v : triangles[u].v)
          supports = supports && normal_[t].dot(v) - offset_[t] <= kOnPlane;
    if (supports) supporting_[surface_[t]][t / 64] |= uint64_t(1) << (t % 64);
  }
}

OccluderPlanes::Sides OccluderPlanes::Classify(const std::vector<Eigen::Vector3d>& points) const {
  Sides s;
  for (const auto& p : points) s.box.extend(p);
  if (!enabled_) return s;
  s.front.assign(words_, 0);
  s.behind.assign(words_, 0);
  s.on.assign(words_, 0);
  for (size_t t = 0; t < normal_.size(); ++t) {
    const uint64_t bit = uint64_t(1) << (t % 64);
    if (normal_[t].isZero()) continue;
    for (const auto& p : points) {
      const double d = normal_[t].dot(p) - offset_[t];
      if (d > kOnPlane)
        s.front[t / 64] |= bit;
      else if (d < -kOnPlane)
        s.behind[t / 64] |= bit;
      else
        s.on[t / 64] |= bit;
    }
  }
  return s;
}

bool OccluderPlanes::MayOcclude(const Sides& a, const Sides& b) const {
  if (!enabled_) return true;
  const Eigen::AlignedBox3d box = a.box.merged(b.box);
  for (size_t w = 0; w < words_; ++w) {
    uint64_t crossing = (a.front[w] & b.behind[w]) | (a.behind[w] & b.front[w]) | (a.on[w] & b.on[w]);
    while (crossing) {
      const int bit = __builtin_ctzll(crossing);
      crossing &= crossing - 1;
      if (!box_[w * 64 + bit].intersects(box)) continue;
      // Every point strictly in front of one of the surface's supporting planes?
      const std::vector<uint64_t>& supporting = supporting_[surface_[w * 64 + bit]];
      bool separated = false;
      for (size_t k = 0; k < words_ && !separated; ++k)
        separated = (supporting[k] & a.front[k] & ~a.behind[k] & ~a.on[k] & b.front[k] & ~b.behind[k] &
                     ~b.on[k]) != 0;
      if (!separated) return true;
    }
  }
  return false;
}

}  // namespace lumiere
