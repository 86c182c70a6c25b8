#include "service/archive.h"

#include <archive.h>
#include <archive_entry.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "core/base/error.h"

namespace lumiere {
namespace {

namespace fs = std::filesystem;

class ZipTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("lumiere_zip_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "out");
  }
  void TearDown() override { fs::remove_all(dir_); }
  // A zip of entries (name, contents; a symlink where `link` is set), as a hostile client makes.
  fs::path Make(const std::vector<std::pair<std::string, std::string>>& entries,
                const std::string& link = "") {
    const fs::path zip = dir_ / "in.zip";
    archive* a = archive_write_new();
    archive_write_set_format_zip(a);
    archive_write_open_filename(a, zip.c_str());
    for (const auto& [name, data] : entries) {
      archive_entry* e = archive_entry_new();
      archive_entry_set_pathname(e, name.c_str());
      if (!link.empty() && name == link) {
        archive_entry_set_filetype(e, AE_IFLNK);
        archive_entry_set_symlink(e, data.c_str());
        archive_entry_set_size(e, 0);
        archive_write_header(a, e);
      } else {
        archive_entry_set_filetype(e, AE_IFREG);
        archive_entry_set_perm(e, 0644);
        archive_entry_set_size(e, la_int64_t(data.size()));
        archive_write_header(a, e);
        archive_write_data(a, data.data(), data.size());
      }
      archive_entry_free(e);
    }
    archive_write_close(a);
    archive_write_free(a);
    return zip;
  }
  fs::path dir_;
};

TEST_F(ZipTest, UnpacksFilesAndFolders) {
  ExtractZip(Make({{"room/scene.obj", "v 0 0 0\n"}, {"room/tags.json", "{}"}}), dir_ / "out", {});
  std::ifstream in(dir_ / "out/room/scene.obj");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "v 0 0 0");
}

TEST_F(ZipTest, RefusesNamesThatLeave) {
  for (const std::string name : {"../escape.txt", "/etc/passwd", "a/../../b", "a\\..\\b", "C:/x"}) {
    fs::remove_all(dir_ / "out");
    fs::create_directories(dir_ / "out");
    EXPECT_THROW(ExtractZip(Make({{name, "x"}}), dir_ / "out", {}), InputError) << name;
    EXPECT_FALSE(fs::exists(dir_ / "escape.txt"));
    EXPECT_TRUE(fs::is_empty(dir_ / "out")) << name;
  }
}

TEST_F(ZipTest, RefusesLinks) {
  EXPECT_THROW(ExtractZip(Make({{"link", "/etc"}, {"link/passwd", "x"}}, "link"), dir_ / "out", {}),
               InputError);
  EXPECT_FALSE(fs::exists(dir_ / "out/link"));
}

TEST_F(ZipTest, LimitsEntriesAndSize) {
  ZipLimits few;
  few.max_entries = 2;
  EXPECT_THROW(ExtractZip(Make({{"a", "1"}, {"b", "2"}, {"c", "3"}}), dir_ / "out", few), InputError);
  fs::remove_all(dir_ / "out");
  fs::create_directories(dir_ / "out");
  ZipLimits small;
  small.max_unpacked_bytes = 1000;
  EXPECT_THROW(ExtractZip(Make({{"big", std::string(5000, 'x')}}), dir_ / "out", small), InputError);
}

TEST_F(ZipTest, RefusesWhatIsNoZip) {
  std::ofstream(dir_ / "not.zip") << "hello";
  EXPECT_THROW(ExtractZip(dir_ / "not.zip", dir_ / "out", {}), InputError);
}

TEST_F(ZipTest, WritesWhatItReadsBack) {
  std::ofstream(dir_ / "a.txt") << "alpha";
  WriteZip({{"x/a.txt", dir_ / "a.txt"}}, dir_ / "w.zip");
  ExtractZip(dir_ / "w.zip", dir_ / "out", {});
  std::ifstream in(dir_ / "out/x/a.txt");
  std::string text;
  in >> text;
  EXPECT_EQ(text, "alpha");
  EXPECT_FALSE(fs::exists(dir_ / "w.zip.partial"));
}

TEST(SafeRelativePath, Forms) {
  EXPECT_TRUE(IsSafeRelativePath("a/b.txt"));
  EXPECT_TRUE(IsSafeRelativePath("maps/"));
  EXPECT_FALSE(IsSafeRelativePath(""));
  EXPECT_FALSE(IsSafeRelativePath("a//b"));
  EXPECT_FALSE(IsSafeRelativePath("./a"));
  EXPECT_FALSE(IsSafeRelativePath("a/.."));
  EXPECT_FALSE(IsSafeRelativePath(std::string("a\0b", 3)));
  EXPECT_FALSE(IsSafeRelativePath("caf\xc3\xa9"));
}

}  // namespace
}  // namespace lumiere
