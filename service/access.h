// Who may use the service, and from where (docs/appliance.md, "Threat
// model"). On loopback nobody needs a token; on any other address every
// request but the page's static files needs one: a bearer token
// (Authorization: Bearer TOKEN, for curl), or the session cookie that
// POST /api/session gives for it (HttpOnly, SameSite=Strict, so that <img>
// and EventSource carry it and other sites' pages cannot). The Host header
// must name the service (DNS rebinding), and a request that changes state
// must come from the service's own page when it says where it comes from
// (Origin).
#pragma once
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace lumiere {

// Whether `host` (an address to listen on) is loopback: 127.0.0.0/8, ::1, localhost.
bool IsLoopback(const std::string& host);

// The token in `file`, made (32 random bytes as hex, mode 0600) when the file
// does not exist; `created` says whether it was.
std::string ReadOrCreateToken(const std::filesystem::path& file, bool* created);

// Constant-time comparison (a token's bytes are not revealed by timing).
bool SameSecret(const std::string& a, const std::string& b);

// The host name of a Host header ("[::1]:8080" -> "::1", "a.local:80" -> "a.local").
std::string HostName(const std::string& host_header);

class Access {
 public:
  // `token` empty: no token needed (loopback). `hosts`: the names the Host
  // header may carry, besides the loopback names.
  Access(std::string token, std::vector<std::string> hosts);
  bool token_required() const { return !token_.empty(); }
  bool HostAllowed(const std::string& host_header) const;
  // For a state change: an Origin header, when present, must be this
  // service (scheme://Host).
  bool OriginAllowed(const std::string& origin, const std::string& host_header) const;
  // Whether the request carries the token or a live session.
  bool Authorised(const std::string& authorization_header, const std::string& cookie_header) const;
  // A new session for a correct token (nullopt otherwise): the cookie's value.
  std::optional<std::string> Login(const std::string& token);
  static constexpr const char* kCookie = "lumiere_session";

 private:
  std::string token_;
  std::set<std::string> hosts_;
  mutable std::mutex mutex_;
  std::set<std::string> sessions_;  // at most kMaxSessions, oldest dropped
  std::vector<std::string> order_;
};

}  // namespace lumiere
