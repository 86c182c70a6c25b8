// The forward model's reuse: building it (form factors and pixel
// geometry, once per view) against re-rendering it for new reflectances (what
// each pass of the inverse costs), on the diffuse-room fixture's view.
#include <benchmark/benchmark.h>

#include "core/io/bundle.h"
#include "core/render/forward.h"

namespace {

struct Room {
  lumiere::Bundle bundle = lumiere::LoadBundle(LUMIERE_SOURCE_DIR "/fixtures/room_diffuse/bundle");
  lumiere::Rigid3d pose;  // a fixed pose near the true one (registration is not timed here)
  Room() {
    const Eigen::Vector3d centre(3.4, 0.35, 1.55);
    const Eigen::Vector3d z = (Eigen::Vector3d(1.2, 2.5, 1.05) - centre).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
    pose.R.row(0) = x;
    pose.R.row(1) = z.cross(x);
    pose.R.row(2) = z;
    pose.t = -pose.R * centre;
  }
};

const Room& TheRoom() {
  static const Room room;
  return room;
}

lumiere::ForwardOptions Options(double element_size) {
  lumiere::ForwardOptions options;
  options.radiosity.mesh.element_size = element_size;
  return options;
}

void BM_ForwardBuild(benchmark::State& state) {
  const Room& room = TheRoom();
  const double size = state.range(0) / 100.0;
  int elements = 0;
  for (auto _ : state) {
    const lumiere::ForwardModel model(room.bundle.scene, &*room.bundle.tags, room.bundle.camera->camera,
                                      room.pose, Options(size));
    elements = model.system().size();
  }
  state.counters["elements"] = elements;
}

void BM_ForwardRender(benchmark::State& state) {
  const Room& room = TheRoom();
  const lumiere::ForwardModel model(room.bundle.scene, &*room.bundle.tags, room.bundle.camera->camera,
                                    room.pose, Options(state.range(0) / 100.0));
  std::vector<Eigen::Vector3d> rho(room.bundle.scene.objects.size(), Eigen::Vector3d::Constant(0.5));
  const auto ke = model.SceneKe();
  for (auto _ : state) {
    rho[0].x() = rho[0].x() == 0.5 ? 0.6 : 0.5;  // new reflectances each time
    benchmark::DoNotOptimize(model.Render(rho, ke));
  }
  state.counters["elements"] = model.system().size();
}

BENCHMARK(BM_ForwardBuild)->Arg(50)->Arg(25)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_ForwardRender)->Arg(50)->Arg(25)->Unit(benchmark::kMillisecond);

}  // namespace
