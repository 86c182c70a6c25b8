#include "service/access.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>

namespace lumiere {
namespace {

TEST(Access, LoopbackNeedsNoToken) {
  Access open("", {});
  EXPECT_FALSE(open.token_required());
  EXPECT_TRUE(open.Authorised("", ""));
  EXPECT_FALSE(open.Login("anything").has_value());
}

TEST(Access, HostHeaderMustNameTheService) {
  Access access("", {"lumiere.local"});
  EXPECT_TRUE(access.HostAllowed("127.0.0.1:8080"));
  EXPECT_TRUE(access.HostAllowed("localhost"));
  EXPECT_TRUE(access.HostAllowed("[::1]:8080"));
  EXPECT_TRUE(access.HostAllowed("Lumiere.Local:8080"));
  EXPECT_FALSE(access.HostAllowed("attacker.example:8080"));  // DNS rebinding
  EXPECT_FALSE(access.HostAllowed(""));
  EXPECT_FALSE(access.HostAllowed("[::1"));
}

TEST(Access, OriginOfAStateChangeMustBeThePage) {
  Access access("", {});
  EXPECT_TRUE(access.OriginAllowed("", "127.0.0.1:8080"));  // curl sends none
  EXPECT_TRUE(access.OriginAllowed("http://127.0.0.1:8080", "127.0.0.1:8080"));
  EXPECT_FALSE(access.OriginAllowed("http://evil.example", "127.0.0.1:8080"));
  EXPECT_FALSE(access.OriginAllowed("http://127.0.0.1:9999", "127.0.0.1:8080"));
  EXPECT_FALSE(access.OriginAllowed("null", "127.0.0.1:8080"));
}

TEST(Access, TokenOrSessionCookie) {
  const std::string token = "0123456789abcdef0123456789abcdef";
  Access access(token, {});
  EXPECT_TRUE(access.token_required());
  EXPECT_FALSE(access.Authorised("", ""));
  EXPECT_TRUE(access.Authorised("Bearer " + token, ""));
  EXPECT_TRUE(access.Authorised("bearer " + token, ""));  // the scheme is case-insensitive
  EXPECT_FALSE(access.Authorised("Bearer " + token.substr(1), ""));
  EXPECT_FALSE(access.Authorised("Basic " + token, ""));
  EXPECT_FALSE(access.Login("wrong").has_value());
  const std::optional<std::string> session = access.Login(token);
  ASSERT_TRUE(session.has_value());
  EXPECT_EQ(session->size(), 64u);
  EXPECT_TRUE(access.Authorised("", "a=b; lumiere_session=" + *session + "; c=d"));
  std::string other = *session;
  other.back() = other.back() == '0' ? '1' : '0';  // one digit changed
  EXPECT_FALSE(access.Authorised("", "lumiere_session=" + other));
  EXPECT_FALSE(access.Authorised("", "other=" + *session));
}

TEST(Access, TokenFileIsMadeOnceAndPrivate) {
  const auto dir = std::filesystem::temp_directory_path() / ("lumiere_token_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  bool created = false;
  const std::string first = ReadOrCreateToken(dir / "token", &created);
  EXPECT_TRUE(created);
  EXPECT_EQ(first.size(), 64u);
  struct stat s {};
  ASSERT_EQ(::stat((dir / "token").c_str(), &s), 0);
  EXPECT_EQ(s.st_mode & 0777, 0600u);
  EXPECT_EQ(ReadOrCreateToken(dir / "token", &created), first);
  EXPECT_FALSE(created);
  std::filesystem::remove_all(dir);
}

TEST(Access, SecretsCompareWhole) {
  EXPECT_TRUE(SameSecret("abc", "abc"));
  EXPECT_FALSE(SameSecret("abc", "abd"));
  EXPECT_FALSE(SameSecret("abc", "abcd"));
  EXPECT_FALSE(SameSecret("", ""));
}

}  // namespace
}  // namespace lumiere
