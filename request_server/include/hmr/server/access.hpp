// Who may use the HTTP API: bearer tokens with a role, kept in an SQLite file of their own
// (credentials apart from the queue, readable by the server's user only). docs/security.md.
//
// A token reads "hmr_<id>_<secret>", the secret 32 random bytes in hex. The file keeps only the
// SHA-256 of the secret: a copy of the file lets nobody in. The id finds the row; the hashes are
// compared in constant time. A 256-bit random secret needs no salt or slow hash (nothing to guess).
//
// The server reads the file on every request, so a token issued or revoked by the `token`
// command (another process, on the same file) counts from the next request, without a restart.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

struct sqlite3;

namespace hmr::server {

// device: a handheld; submits, reads and cancels what it submitted (under its name).
// operator: everything, cancels any request. viewer: reads everything, changes nothing.
enum class Role { device, operator_role, viewer };
std::string to_string(Role role);
std::optional<Role> parse_role(std::string_view text);

// An authenticated caller.
struct Credential {
  std::int64_t token_id = 0;
  std::string name;  // the device or person; a device's requests are the ones under its name
  Role role = Role::viewer;
};

struct TokenInfo {
  Credential credential;
  std::int64_t created_unix_s = 0;
  std::optional<std::int64_t> revoked_unix_s;
};

// Token names: 1 to 64 of [A-Za-z0-9._-], not all digits (`token revoke` takes an id or a name).
// Empty when fine, else the reason.
std::string check_token_name(std::string_view name);

class TokenStore {
 public:
  // Opens, creating with mode 0600 if missing. Throws StoreError.
  explicit TokenStore(const std::filesystem::path& file);
  ~TokenStore();
  TokenStore(const TokenStore&) = delete;
  TokenStore& operator=(const TokenStore&) = delete;

  const std::filesystem::path& file() const { return file_; }

  struct Issued {
    TokenInfo info;
    std::string token;  // shown once: only its hash is kept
  };
  // Throws std::invalid_argument for a bad name.
  Issued add(Role role, const std::string& name);
  std::vector<TokenInfo> list() const;  // in id order, revoked ones too
  // Revokes the token `id`, or every live token named `name`; returns those revoked now.
  std::vector<TokenInfo> revoke(std::int64_t id);
  std::vector<TokenInfo> revoke(const std::string& name);
  std::size_t live() const;  // tokens not revoked

  // The caller a presented token stands for; std::nullopt when malformed, unknown or revoked.
  std::optional<Credential> authenticate(std::string_view token) const;

 private:
  struct Statements;
  std::vector<TokenInfo> revoke_live(const std::vector<TokenInfo>& tokens);

  std::filesystem::path file_;
  sqlite3* db_ = nullptr;
  std::unique_ptr<Statements> st_;
  mutable std::mutex mutex_;
};

}  // namespace hmr::server
