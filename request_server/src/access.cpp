#include "hmr/server/access.hpp"

#include <fcntl.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/rand.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstring>
#include <stdexcept>

#include "sqlite_statement.hpp"

namespace hmr::server {

using sqlite::Statement;

std::string to_string(Role role) {
  switch (role) {
    case Role::device: return "device";
    case Role::operator_role: return "operator";
    case Role::viewer: return "viewer";
  }
  return "viewer";
}

std::optional<Role> parse_role(std::string_view text) {
  if (text == "device") return Role::device;
  if (text == "operator") return Role::operator_role;
  if (text == "viewer") return Role::viewer;
  return std::nullopt;
}

std::string check_token_name(std::string_view name) {
  if (name.empty() || name.size() > 64) return "must be 1 to 64 characters";
  const bool allowed = std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
  });
  if (!allowed) return "may hold only letters, digits, '.', '_' and '-'";
  if (std::all_of(name.begin(), name.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
    return "must not be all digits (a number names a token id)";
  return {};
}

namespace {

constexpr int kTokenSchemaVersion = 1;
constexpr const char* kTokenSchema = R"sql(
CREATE TABLE tokens (
  id         INTEGER PRIMARY KEY AUTOINCREMENT,
  name       TEXT    NOT NULL,
  role       TEXT    NOT NULL CHECK (role IN ('device', 'operator', 'viewer')),
  secret_sha256 BLOB NOT NULL,
  created_s  INTEGER NOT NULL,
  revoked_s  INTEGER
);
)sql";
constexpr const char* kTokenColumns = "id, name, role, created_s, revoked_s";

constexpr std::size_t kSecretBytes = 32;
using Digest = std::array<unsigned char, 32>;

Digest sha256(std::string_view text) {
  Digest out{};
  unsigned int size = 0;
  if (EVP_Digest(text.data(), text.size(), out.data(), &size, EVP_sha256(), nullptr) != 1 || size != out.size())
    throw std::runtime_error("SHA-256 failed (OpenSSL)");
  return out;
}

std::string hex(const unsigned char* bytes, std::size_t size) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < size; ++i) {
    out += digits[bytes[i] >> 4];
    out += digits[bytes[i] & 15];
  }
  return out;
}

std::int64_t unix_now() {
  return std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

TokenInfo read_token(sqlite3_stmt* s) {
  TokenInfo t;
  t.credential.token_id = sqlite3_column_int64(s, 0);
  t.credential.name = sqlite::text(s, 1);
  t.credential.role = parse_role(sqlite::text(s, 2)).value_or(Role::viewer);  // the CHECK allows no other
  t.created_unix_s = sqlite3_column_int64(s, 3);
  t.revoked_unix_s = sqlite::opt_int(s, 4);
  return t;
}

}  // namespace

struct TokenStore::Statements {
  Statements(sqlite3* db, const std::filesystem::path& f)
      : begin(db, "BEGIN IMMEDIATE", f),
        commit(db, "COMMIT", f),
        insert(db, "INSERT INTO tokens (name, role, secret_sha256, created_s) VALUES (?, ?, ?, ?)", f),
        select_secret(db, "SELECT name, role, secret_sha256 FROM tokens WHERE id = ? AND revoked_s IS NULL", f),
        select_all(db, std::string("SELECT ") + kTokenColumns + " FROM tokens ORDER BY id", f),
        revoke(db, "UPDATE tokens SET revoked_s = ? WHERE id = ? AND revoked_s IS NULL", f),
        count_live(db, "SELECT COUNT(*) FROM tokens WHERE revoked_s IS NULL", f) {}
  Statement begin, commit, insert, select_secret, select_all, revoke, count_live;
};

TokenStore::TokenStore(const std::filesystem::path& file) : file_(file) {
  // Created owner-only before SQLite sees it; SQLite gives its -wal and -shm files the same mode.
  const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600);
  if (fd < 0) throw StoreError("cannot open token file " + file.string() + ": " + std::strerror(errno));
  ::close(fd);
  db_ = sqlite::open(file_);
  try {
    const int version = sqlite::user_version(db_, file_);
    if (version == 0) {
      sqlite::exec(db_, file_, "BEGIN IMMEDIATE", "creating the token schema");
      if (!sqlite::empty(db_)) {
        sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
        throw StoreError(file_.string() + ": not a token file (it has other tables)");
      }
      sqlite::exec(db_, file_, kTokenSchema, "creating the token schema");
      sqlite::exec(db_, file_, ("PRAGMA user_version = " + std::to_string(kTokenSchemaVersion)).c_str(),
                   "setting the schema version");
      sqlite::exec(db_, file_, "COMMIT", "creating the token schema");
    } else if (version != kTokenSchemaVersion) {
      throw StoreError(file_.string() + ": token schema version " + std::to_string(version) +
                       ", this server reads version " + std::to_string(kTokenSchemaVersion));
    }
    st_ = std::make_unique<Statements>(db_, file_);
  } catch (...) {
    st_.reset();
    sqlite3_close_v2(db_);
    throw;
  }
}

TokenStore::~TokenStore() {
  st_.reset();
  if (db_) sqlite3_close_v2(db_);
}

TokenStore::Issued TokenStore::add(Role role, const std::string& name) {
  if (const std::string why = check_token_name(name); !why.empty())
    throw std::invalid_argument("token name '" + name + "' " + why);
  std::array<unsigned char, kSecretBytes> bytes{};
  if (RAND_bytes(bytes.data(), static_cast<int>(bytes.size())) != 1)
    throw std::runtime_error("no random bytes for a token (OpenSSL RAND_bytes failed)");
  const std::string secret = hex(bytes.data(), bytes.size());
  const Digest digest = sha256(secret);
  const std::lock_guard lock(mutex_);
  Issued out;
  out.info.credential.name = name;
  out.info.credential.role = role;
  out.info.created_unix_s = unix_now();
  {
    Statement::Use use(st_->insert);
    use.bind(name).bind(to_string(role)).blob(digest.data(), digest.size()).bind(out.info.created_unix_s);
    use.step("storing a token");
  }
  out.info.credential.token_id = sqlite3_last_insert_rowid(db_);
  out.token = "hmr_" + std::to_string(out.info.credential.token_id) + "_" + secret;
  return out;
}

std::vector<TokenInfo> TokenStore::list() const {
  const std::lock_guard lock(mutex_);
  Statement::Use use(st_->select_all);
  std::vector<TokenInfo> out;
  while (use.step("listing tokens")) out.push_back(read_token(use.row()));
  return out;
}

std::size_t TokenStore::live() const {
  const std::lock_guard lock(mutex_);
  Statement::Use use(st_->count_live);
  use.step("counting tokens");
  return static_cast<std::size_t>(sqlite3_column_int64(use.row(), 0));
}

std::vector<TokenInfo> TokenStore::revoke_live(const std::vector<TokenInfo>& tokens) {
  const std::lock_guard lock(mutex_);
  sqlite::Transaction tx(
      db_, [this] { Statement::Use(st_->begin).step("starting a transaction"); },
      [this] { Statement::Use(st_->commit).step("committing a revocation"); });
  const std::int64_t now = unix_now();
  std::vector<TokenInfo> out;
  for (TokenInfo t : tokens) {
    Statement::Use use(st_->revoke);
    use.bind(now).bind(t.credential.token_id);
    use.step("revoking a token");
    if (sqlite3_changes(db_) == 0) continue;
    t.revoked_unix_s = now;
    out.push_back(std::move(t));
  }
  tx.commit();
  return out;
}

std::vector<TokenInfo> TokenStore::revoke(std::int64_t id) {
  std::vector<TokenInfo> match;
  for (const TokenInfo& t : list())
    if (t.credential.token_id == id && !t.revoked_unix_s) match.push_back(t);
  return revoke_live(match);
}

std::vector<TokenInfo> TokenStore::revoke(const std::string& name) {
  std::vector<TokenInfo> match;
  for (const TokenInfo& t : list())
    if (t.credential.name == name && !t.revoked_unix_s) match.push_back(t);
  return revoke_live(match);
}

std::optional<Credential> TokenStore::authenticate(std::string_view token) const {
  // "hmr_<id>_<64 hex digits>"
  constexpr std::string_view prefix = "hmr_";
  if (token.substr(0, prefix.size()) != prefix) return std::nullopt;
  token.remove_prefix(prefix.size());
  const auto cut = token.find('_');
  if (cut == std::string_view::npos) return std::nullopt;
  std::int64_t id = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + cut, id);
  if (ec != std::errc{} || end != token.data() + cut) return std::nullopt;
  const std::string_view secret = token.substr(cut + 1);
  if (secret.size() != 2 * kSecretBytes) return std::nullopt;
  const Digest presented = sha256(secret);

  const std::lock_guard lock(mutex_);
  Statement::Use use(st_->select_secret);
  use.bind(id);
  if (!use.step("reading a token")) return std::nullopt;
  const void* stored = sqlite3_column_blob(use.row(), 2);
  if (!stored || sqlite3_column_bytes(use.row(), 2) != static_cast<int>(presented.size())) return std::nullopt;
  if (CRYPTO_memcmp(stored, presented.data(), presented.size()) != 0) return std::nullopt;
  Credential c;
  c.token_id = id;
  c.name = sqlite::text(use.row(), 0);
  c.role = parse_role(sqlite::text(use.row(), 1)).value_or(Role::viewer);
  return c;
}

}  // namespace hmr::server
