#include "service/access.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <stdexcept>

#include "core/base/text_file.h"

namespace lumiere {
namespace {

constexpr size_t kMaxSessions = 64;

std::string RandomHex(size_t bytes) {
  std::random_device random;  // /dev/urandom on Linux
  static const char digits[] = "0123456789abcdef";
  std::string out;
  for (size_t i = 0; i < bytes; ++i) {
    const unsigned v = random() & 0xff;
    out += digits[v >> 4];
    out += digits[v & 15];
  }
  return out;
}

std::string Trim(std::string s) {
  const auto space = [](unsigned char c) { return std::isspace(c) != 0; };
  while (!s.empty() && space(s.back())) s.pop_back();
  s.erase(s.begin(), std::find_if_not(s.begin(), s.end(), space));
  return s;
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

}  // namespace

bool IsLoopback(const std::string& host) {
  if (host == "localhost" || host == "::1" || host == "[::1]") return true;
  in_addr address{};
  return inet_pton(AF_INET, host.c_str(), &address) == 1 && (ntohl(address.s_addr) >> 24) == 127;
}

std::string ReadOrCreateToken(const std::filesystem::path& file, bool* created) {
  *created = false;
  if (std::filesystem::exists(file)) {
    const std::string token = Trim(ReadTextFile(file, file.string()));
    if (token.size() < 16)
      throw std::runtime_error(file.string() + ": a token of at least 16 characters expected");
    return token;
  }
  const std::string token = RandomHex(32);
  const std::string temporary = file.string() + ".partial";
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0) throw std::runtime_error(file.string() + ": cannot create the token file");
  const std::string line = token + "\n";
  const bool written = ::write(fd, line.data(), line.size()) == ssize_t(line.size());
  ::close(fd);
  if (!written || std::rename(temporary.c_str(), file.c_str()) != 0) {
    std::remove(temporary.c_str());
    throw std::runtime_error(file.string() + ": cannot write the token file");
  }
  *created = true;
  return token;
}

bool SameSecret(const std::string& a, const std::string& b) {
  unsigned char differ = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < a.size(); ++i)
    differ |= (unsigned char)(a[i] ^ b[i % std::max<size_t>(b.size(), 1)]);
  return differ == 0 && !b.empty();
}

std::string HostName(const std::string& host_header) {
  std::string h = Lower(Trim(host_header));
  if (!h.empty() && h[0] == '[') {
    const size_t close = h.find(']');
    return close == std::string::npos ? "" : h.substr(1, close - 1);
  }
  const size_t colon = h.find(':');
  return colon == std::string::npos ? h : h.substr(0, colon);
}

Access::Access(std::string token, std::vector<std::string> hosts) : token_(std::move(token)) {
  for (const std::string& h : hosts) hosts_.insert(Lower(h));
}

bool Access::HostAllowed(const std::string& host_header) const {
  const std::string name = HostName(host_header);
  if (name.empty()) return false;
  return IsLoopback(name) || hosts_.count(name) > 0;
}

bool Access::OriginAllowed(const std::string& origin, const std::string& host_header) const {
  if (origin.empty()) return true;  // not a browser's cross-site request (curl, the page's own GET)
  const std::string o = Lower(Trim(origin));
  const std::string host = Lower(Trim(host_header));
  return o == "http://" + host || o == "https://" + host;
}

bool Access::Authorised(const std::string& authorization_header, const std::string& cookie_header) const {
  if (!token_required()) return true;
  // The scheme's name is case-insensitive (RFC 7235).
  const std::string bearer = "bearer ";
  if (Lower(authorization_header.substr(0, bearer.size())) == bearer &&
      SameSecret(Trim(authorization_header.substr(bearer.size())), token_))
    return true;
  // Cookie: a=b; lumiere_session=VALUE; c=d
  const std::string key = std::string(kCookie) + "=";
  size_t at = 0;
  while (at < cookie_header.size()) {
    size_t end = cookie_header.find(';', at);
    if (end == std::string::npos) end = cookie_header.size();
    const std::string pair = Trim(cookie_header.substr(at, end - at));
    if (pair.rfind(key, 0) == 0) {
      const std::string value = pair.substr(key.size());
      std::lock_guard lock(mutex_);
      for (const std::string& s : sessions_)
        if (SameSecret(value, s)) return true;
    }
    at = end + 1;
  }
  return false;
}

std::optional<std::string> Access::Login(const std::string& token) {
  if (!token_required() || !SameSecret(Trim(token), token_)) return std::nullopt;
  const std::string session = RandomHex(32);
  std::lock_guard lock(mutex_);
  sessions_.insert(session);
  order_.push_back(session);
  if (order_.size() > kMaxSessions) {
    sessions_.erase(order_.front());
    order_.erase(order_.begin());
  }
  return session;
}

}  // namespace lumiere
