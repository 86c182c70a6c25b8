#include "core/base/text_file.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/base/error.h"
#include "core/base/output_folder.h"

namespace lumiere {
namespace {

std::string Utf16(const std::u16string& text, bool big_endian) {
  std::string bytes = big_endian ? "\xFE\xFF" : "\xFF\xFE";
  for (char16_t u : text) {
    const char hi = char(u >> 8), lo = char(u & 0xFF);
    bytes += big_endian ? std::string{hi, lo} : std::string{lo, hi};
  }
  return bytes;
}

TEST(RemoveStagedOutputs, RemovesTheStagingAndTheTemporaryFilesOpenNow) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "staged_outputs";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    StagedDir staged(dir / "out");
    WriteFileAtomic(staged.path() / "a.txt", "a\n");
    const StagedPath temporary(dir / "x.tmp");
    WriteFileAtomic(dir / "x.tmp", "partial\n");
    ASSERT_TRUE(std::filesystem::exists(staged.path()));
    RemoveStagedOutputs();  // as the signal watchdog does before it ends the process
    EXPECT_FALSE(std::filesystem::exists(staged.path()));
    EXPECT_FALSE(std::filesystem::exists(dir / "x.tmp"));
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  // A committed folder is not staged any more: it stays.
  {
    StagedDir staged(dir / "kept");
    staged.Commit();
  }
  RemoveStagedOutputs();
  EXPECT_TRUE(std::filesystem::exists(dir / "kept" / kOutputMarker));
  std::filesystem::remove_all(dir);
}

TEST(AsUtf8, KeepsUtf8AndDropsItsByteOrderMark) {
  std::string encoding = "unchanged";
  EXPECT_EQ(AsUtf8("v 1 2 3\r\n", "scene.obj", &encoding), "v 1 2 3\r\n");
  EXPECT_EQ(AsUtf8("\xEF\xBB\xBFo caf\xC3\xA9\n", "scene.obj", &encoding), "o caf\xC3\xA9\n");
  EXPECT_EQ(encoding, "unchanged");
}

TEST(AsUtf8, ConvertsUtf16InEitherByteOrder) {
  // "o café 𝄞" (a character beyond the basic plane: a surrogate pair).
  const std::u16string text = u"o caf\u00e9 \U0001D11E\n";
  const std::string utf8 = "o caf\xC3\xA9 \xF0\x9D\x84\x9E\n";
  for (bool big : {false, true}) {
    std::string encoding;
    EXPECT_EQ(AsUtf8(Utf16(text, big), "scene.obj", &encoding), utf8);
    EXPECT_EQ(encoding, big ? "UTF-16BE" : "UTF-16LE");
  }
}

TEST(AsUtf8, MalformedUtf16IsAnErrorNamingTheFile) {
  auto refusal = [](const std::string& bytes) {
    try {
      AsUtf8(bytes, "scene.obj");
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "scene.obj");
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(refusal(Utf16(u"o a", false) + "x").find("odd number of bytes"), std::string::npos);
  EXPECT_NE(refusal(Utf16(std::u16string{u'o', char16_t(0xDC00)}, true)).find("byte 4"), std::string::npos);
  EXPECT_NE(refusal(Utf16(std::u16string{char16_t(0xD800), u'o'}, true)).find("unpaired"), std::string::npos);
  EXPECT_NE(refusal(Utf16(std::u16string{char16_t(0xD800)}, false)).find("unpaired"), std::string::npos);
}

}  // namespace
}  // namespace lumiere
