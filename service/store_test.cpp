#include "service/store.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "core/base/text_file.h"

namespace lumiere {
namespace {

namespace fs = std::filesystem;

class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("lumiere_store_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  static void Add(Store& store, const std::string& id, const std::string& state) {
    fs::create_directories(store.CaptureDir(id));
    store.WriteRecord({{"id", id}, {"created", "2026-12-24T00:00:00Z"}, {"state", state}});
  }
  fs::path dir_;
};

TEST_F(StoreTest, IdsHaveTheServicesFormOnly) {
  Store store(dir_);
  const std::string id = store.NewCaptureId();
  EXPECT_TRUE(IsCaptureId(id)) << id;
  EXPECT_TRUE(fs::is_directory(store.CaptureDir(id)));
  for (const std::string bad : {"", "..", "../x", "20261224-062926-03c", "20261224-062926-03c7/..",
                                "20261224-062926-03C7", "/etc/passwd"})
    EXPECT_FALSE(IsCaptureId(bad)) << bad;
  EXPECT_FALSE(store.Record("..").has_value());
}

TEST_F(StoreTest, RunningJobsReadAsInterruptedAfterARestart) {
  {
    Store store(dir_);
    Add(store, "20261224-000001-0001", kDone);
    Add(store, "20261224-000002-0002", kRecovering);
  }
  Store again(dir_);
  EXPECT_EQ(again.Record("20261224-000001-0001")->value("state", ""), kDone);
  const nlohmann::json r = *again.Record("20261224-000002-0002");
  EXPECT_EQ(r.value("state", ""), kInterrupted);
  EXPECT_EQ(r.value("interrupted_in", ""), kRecovering);
  EXPECT_NE(r.value("error", "").find("stopped"), std::string::npos);
  const std::vector<nlohmann::json> listed = again.Records();
  ASSERT_EQ(listed.size(), 2u);
  EXPECT_EQ(listed[0].value("id", ""), "20261224-000002-0002");  // newest first
}

// Each removal frees 50 bytes in this count: the oldest finished captures go
// first, never a running one, and a shortfall nothing can cover is an error.
TEST_F(StoreTest, KeepFreeRemovesTheOldestFinishedFirst) {
  const std::vector<std::string> finished = {"20261224-000002-0002", "20261224-000003-0003",
                                             "20261224-000004-0004"};
  // 100 bytes free, and 50 more for each finished capture's folder gone.
  std::function<uint64_t()> free_bytes = [] { return uint64_t(100); };
  Store store(dir_, [&] { return free_bytes(); });
  Add(store, "20261224-000001-0001", kRecovering);
  Add(store, finished[0], kDone);
  Add(store, finished[1], kFailed);
  Add(store, finished[2], kDone);
  free_bytes = [&] {
    uint64_t bytes = 100;
    for (const std::string& id : finished) bytes += fs::exists(store.CaptureDir(id)) ? 0 : 50;
    return bytes;
  };
  EXPECT_TRUE(store.EnsureFree(0).empty());
  EXPECT_TRUE(store.EnsureFree(100).empty());
  EXPECT_EQ(store.EnsureFree(200), (std::vector<std::string>{finished[0], finished[1]}));
  EXPECT_TRUE(fs::exists(store.CaptureDir(finished[2])));
  EXPECT_THROW(store.EnsureFree(1000), std::runtime_error);
  EXPECT_FALSE(fs::exists(store.CaptureDir(finished[2])));
  EXPECT_TRUE(fs::exists(store.CaptureDir("20261224-000001-0001"))) << "a running capture was removed";
}

TEST_F(StoreTest, TheSameSceneAgainIsNoNewVersion) {
  Store store(dir_);
  const fs::path scene = dir_ / "scene_in";
  fs::create_directories(scene);
  std::ofstream(scene / "scene.obj") << "v 0 0 0\n";
  EXPECT_EQ(store.LatestScene(), 0);
  EXPECT_EQ(store.AddScene(scene, false, true), 1);
  EXPECT_EQ(store.AddScene(scene, false, true), 1);
  std::ofstream(scene / "scene.obj") << "v 1 0 0\n";
  EXPECT_EQ(store.AddScene(scene, false, true), 2);
  EXPECT_EQ(ReadTextFile(store.SceneDir(1) / "scene.obj", "x"), "v 0 0 0\n");
  EXPECT_TRUE(fs::exists(scene / "scene.obj")) << "a copied scene was moved";
}

}  // namespace
}  // namespace lumiere
