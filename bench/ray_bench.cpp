// The visibility rate goal: lumiere's visibility queries (RayCaster::Occluded: Eigen doubles
// in, a fresh intersect context per call, the ray counter) against Embree's
// own single-ray throughput (rtcOccluded1 on float rays prepared in advance)
// on the same scene and the same incoherent rays, one thread each. The
// issue's goal: at least half of Embree's rate; the ratio is the two
// benchmarks' items_per_second (docs/forward.md, "The speed goal").
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>

#include <random>
#include <vector>

#include "core/geometry/raycaster.h"
#include "core/io/bundle.h"

namespace {

// Segments between two random points of the Cornell box's bounds: origins
// and directions uncorrelated from one ray to the next.
struct Rays {
  lumiere::Bundle bundle = lumiere::LoadBundle(LUMIERE_SOURCE_DIR "/fixtures/cornell/bundle");
  lumiere::RayCaster caster{bundle.scene};
  std::vector<Eigen::Vector3d> origin, direction;
  std::vector<double> length;
  Rays() {
    const Eigen::AlignedBox3d box = bundle.scene.Bounds();
    std::mt19937 random(7);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    auto point = [&] {
      const Eigen::Vector3d u(unit(random), unit(random), unit(random));
      return Eigen::Vector3d(box.min() + u.cwiseProduct(box.sizes()));
    };
    for (int k = 0; k < (1 << 18); ++k) {
      const Eigen::Vector3d a = point(), b = point();
      origin.push_back(a);
      length.push_back((b - a).norm());
      direction.push_back((b - a) / length.back());
    }
  }
};

const Rays& TheRays() {
  static const Rays rays;
  return rays;
}

void BM_RayCasterOccluded(benchmark::State& state) {
  const Rays& r = TheRays();
  size_t k = 0, hits = 0;
  for (auto _ : state) {
    hits += r.caster.Occluded(r.origin[k], r.direction[k], 1e-4, r.length[k]);
    k = (k + 1) % r.origin.size();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["occluded"] = double(hits) / double(state.iterations());
}
BENCHMARK(BM_RayCasterOccluded);

// The same triangles in a scene of Embree's own, built as RayCaster builds
// its (robust, high quality), the rays as float RTCRays made beforehand.
void BM_EmbreeOccluded(benchmark::State& state) {
  const Rays& r = TheRays();
  RTCDevice device = rtcNewDevice(nullptr);
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
  const auto& triangles = r.caster.triangles();
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3 * triangles.size()));
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), triangles.size()));
  for (size_t i = 0; i < triangles.size(); ++i)
    for (int v = 0; v < 3; ++v) {
      for (int c = 0; c < 3; ++c) vertices[(3 * i + v) * 3 + c] = float(triangles[i].v[v][c]);
      indices[3 * i + v] = unsigned(3 * i + v);
    }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(scene);
  std::vector<RTCRay> rays(r.origin.size());
  for (size_t k = 0; k < rays.size(); ++k) {
    RTCRay& ray = rays[k];
    ray.org_x = float(r.origin[k].x()), ray.org_y = float(r.origin[k].y()),
    ray.org_z = float(r.origin[k].z());
    ray.dir_x = float(r.direction[k].x()), ray.dir_y = float(r.direction[k].y()),
    ray.dir_z = float(r.direction[k].z());
    ray.tnear = 1e-4f, ray.mask = 0xFFFFFFFFu, ray.flags = 0, ray.time = 0;
  }
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  size_t k = 0, hits = 0;
  for (auto _ : state) {
    RTCRay ray = rays[k];
    ray.tfar = float(r.length[k]);
    rtcOccluded1(scene, &context, &ray);
    hits += ray.tfar < 0;
    k = (k + 1) % rays.size();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["occluded"] = double(hits) / double(state.iterations());
  rtcReleaseScene(scene);
  rtcReleaseDevice(device);
}
BENCHMARK(BM_EmbreeOccluded);

}  // namespace
