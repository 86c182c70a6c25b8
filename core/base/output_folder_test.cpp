#include "core/base/output_folder.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>

#include "core/base/error.h"
#include "core/base/text_file.h"

namespace lumiere {
namespace {

namespace fs = std::filesystem;

class OutputFolderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("lumiere_out_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_ / "bundle" / "frames");
    std::ofstream(root_ / "bundle" / "scene.obj") << "o floor\n";
  }
  void TearDown() override { fs::remove_all(root_); }
  // The message of the InputError `f` throws, "" when it throws none.
  template <typename F>
  static std::string Refusal(F f) {
    try {
      f();
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  fs::path root_;
};

TEST_F(OutputFolderTest, NeverTheInputNorAFolderAboveIt) {
  const fs::path bundle = root_ / "bundle";
  EXPECT_NE(Refusal([&] { CheckOutputFolder("--out", bundle, {bundle}, true); }).find("is the input"),
            std::string::npos);
  EXPECT_NE(Refusal([&] { CheckOutputFolder("--out", root_, {bundle}, true); }).find("holds the input"),
            std::string::npos);
  EXPECT_NE(Refusal([&] { CheckOutputFolder("--out", bundle.string() + "/", {bundle}, true); }), "");
  EXPECT_NE(Refusal([&] { CheckOutputFolder("--out", bundle / "frames" / "..", {bundle}, true); }), "");
  // Inside the bundle is allowed (capture --then recover writes BUNDLE/out).
  EXPECT_EQ(CheckOutputFolder("--out", bundle / "out", {bundle}, false), bundle / "out");
  // But not over what the bundle holds, even with --force.
  std::ofstream(bundle / "frames" / "frame0.png") << "x";
  EXPECT_NE(
      Refusal([&] { CheckOutputFolder("--out", bundle / "frames", {bundle}, true); }).find("inside an input"),
      std::string::npos);
  EXPECT_TRUE(fs::exists(bundle / "frames" / "frame0.png"));
  EXPECT_TRUE(fs::exists(bundle / "scene.obj"));
}

TEST_F(OutputFolderTest, ReplacesOnlyEmptyFoldersAndEarlierOutputs) {
  const fs::path other = root_ / "photos";
  fs::create_directories(other);
  EXPECT_EQ(CheckOutputFolder("--out", other, {}, false), other);  // empty
  std::ofstream(other / "holiday.jpg") << "x";
  const std::string refused = Refusal([&] { CheckOutputFolder("--out", other, {}, false); });
  EXPECT_NE(refused.find("not an earlier lumiere output"), std::string::npos) << refused;
  EXPECT_NE(refused.find("--force"), std::string::npos) << refused;
  EXPECT_EQ(CheckOutputFolder("--out", other, {}, true), other);
  std::ofstream(other / kOutputMarker) << MarkerLine("bundle") << "\n";           // a captured bundle
  EXPECT_NE(Refusal([&] { CheckOutputFolder("--out", other, {}, false); }), "");  // not an output
  EXPECT_EQ(CheckOutputFolder("--out", other, {}, false, "bundle"), other);
  std::ofstream(other / kOutputMarker) << MarkerLine("output") << "\n";
  EXPECT_EQ(CheckOutputFolder("--out", other.string() + "/", {}, false), other);  // trailing slash dropped
  std::ofstream(root_ / "file") << "x";
  EXPECT_NE(Refusal([&] { CheckOutputFolder("--out", root_ / "file", {}, true); }).find("not a folder"),
            std::string::npos);
}

TEST_F(OutputFolderTest, AnOutputFileIsNeverAnInput) {
  const fs::path obj = root_ / "bundle" / "scene.obj";
  EXPECT_NE(Refusal([&] { CheckOutputFile("--out", obj, {obj}); }).find("never overwrites"),
            std::string::npos);
  EXPECT_NE(Refusal([&] { CheckOutputFile("--out", root_ / "bundle", {}); }).find("is a folder"),
            std::string::npos);
  EXPECT_EQ(CheckOutputFile("--out", root_ / "render.exr", {obj}), root_ / "render.exr");
  // An existing file inside an input folder is the input's (render's table beside camera.exr).
  std::ofstream(root_ / "bundle" / "camera.json") << "{}";
  EXPECT_NE(Refusal([&] {
              CheckOutputFile("--out", root_ / "bundle" / "camera.json", {root_ / "bundle"});
            }).find("a file of the input"),
            std::string::npos);
  EXPECT_EQ(CheckOutputFile("--out", root_ / "bundle" / "render.exr", {root_ / "bundle"}),
            root_ / "bundle" / "render.exr");  // a new file there is fine
  // An earlier output's file inside the bundle (BUNDLE/out, as capture --then recover writes) is not the
  // input's.
  fs::create_directories(root_ / "bundle" / "out");
  std::ofstream(root_ / "bundle" / "out" / kOutputMarker) << MarkerLine("output") << "\n";
  std::ofstream(root_ / "bundle" / "out" / "render.exr") << "x";
  EXPECT_EQ(CheckOutputFile("--out", root_ / "bundle" / "out" / "render.exr", {root_ / "bundle"}),
            root_ / "bundle" / "out" / "render.exr");
}

TEST_F(OutputFolderTest, StagedFoldersCarryTheMarkerAndDeadRunsAreCleanedUp) {
  const fs::path out = root_ / "out";
  // A dead run's staging folder (its lock free) and a live one's (locked).
  const fs::path dead = root_ / ".out.partial-999999", live = root_ / ".out.partial-888888";
  fs::create_directories(dead), fs::create_directories(live);
  std::ofstream(dead.string() + ".lock") << "";
  std::ofstream(live.string() + ".lock") << "";
  const int held = ::open((live.string() + ".lock").c_str(), O_RDWR);
  ASSERT_GE(held, 0);
  ASSERT_EQ(::flock(held, LOCK_EX | LOCK_NB), 0);
  {
    StagedDir staged(out.string() + "/");
    ASSERT_EQ(staged.stale_removed().size(), 1u);
    EXPECT_EQ(staged.stale_removed()[0], dead);
    EXPECT_FALSE(fs::exists(dead));
    EXPECT_FALSE(fs::exists(dead.string() + ".lock"));
    EXPECT_TRUE(fs::exists(live));
    WriteFileAtomic(staged.path() / "a.txt", "a");
    staged.Commit();
  }
  ::close(held);
  EXPECT_TRUE(fs::exists(out / kOutputMarker));
  EXPECT_EQ(FilesUnder(out), std::vector<std::string>{(out / "a.txt").string()});  // the marker is not listed
  for (const auto& entry : fs::directory_iterator(root_))  // no lock or staging folder of this run left
    EXPECT_EQ(entry.path().string().find(".out.partial-" + std::to_string(::getpid())), std::string::npos);
}

// A run killed between Commit's two renames left the previous output as
// STAGING.old and no folder in its place: the next run puts it back.
TEST_F(OutputFolderTest, ADeadRunsPreviousOutputIsPutBack) {
  const fs::path out = root_ / "out", dead = root_ / ".out.partial-999999";
  fs::create_directories(dead.string() + ".old");
  std::ofstream(dead.string() + ".old/materials.json") << "{}";
  std::ofstream(dead.string() + ".lock") << "";
  StagedDir staged(out);
  EXPECT_TRUE(fs::exists(out / "materials.json"));
  EXPECT_FALSE(fs::exists(dead.string() + ".old"));
}

TEST_F(OutputFolderTest, SpecialFilesAreRefusedNotRead) {
  const fs::path fifo = root_ / "frame.png";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // Opening a FIFO for reading would block until a writer came.
  std::string refused;
  try {
    ReadTextFile(fifo, "BUNDLE/frame.png");
  } catch (const InputError& e) {
    refused = e.what();
  }
  EXPECT_NE(refused.find("FIFO"), std::string::npos) << refused;
}

TEST(SafeFileName, KeepsNamesInTheirFolderAndUnique) {
  std::set<std::string> taken;
  EXPECT_EQ(SafeFileName("poster", &taken), "poster");
  const std::string escaping = SafeFileName("../../../../somewhere/x", &taken);
  EXPECT_EQ(escaping.find('/'), std::string::npos) << escaping;
  EXPECT_NE(escaping.front(), '.') << escaping;
  EXPECT_EQ(SafeFileName("a b", &taken), "a_b");
  EXPECT_EQ(SafeFileName("a_b", &taken), "a_b-2");
  EXPECT_EQ(SafeFileName("", &taken), "unnamed");
  EXPECT_EQ(SafeFileName(std::string(300, 'x'), &taken).size(), 96u);
}

}  // namespace
}  // namespace lumiere
