// The SQLite pieces both of the server's stores use (requests, tokens): a prepared statement
// that resets itself after each use, a transaction that rolls back unless committed, and the
// connection set-up. Private to the request server: no other target reads SQLite.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>

#include "hmr/fleet.hpp"  // RobotId
#include "hmr/server/request_store.hpp"  // StoreError

namespace hmr::server::sqlite {

// Opens (creating) `file` in WAL mode with synchronous=FULL: a commit is on disk when it returns.
// Throws StoreError naming the file.
sqlite3* open(const std::filesystem::path& file);
// Runs `sql`; throws StoreError "<file>: <what>: <sqlite's message>".
void exec(sqlite3* db, const std::filesystem::path& file, const char* sql, const std::string& what);
// PRAGMA user_version: the schema version a store wrote, 0 for a new file.
int user_version(sqlite3* db, const std::filesystem::path& file);
// True when the file has no tables at all (a new database).
bool empty(sqlite3* db);

// A prepared statement, reset after every use so it holds no read transaction open.
class Statement {
 public:
  Statement(sqlite3* db, const std::string& sql, const std::filesystem::path& file);
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // Binds in order from 1 and resets on destruction.
  class Use {
   public:
    explicit Use(Statement& s) : s_(s) {}
    ~Use() {
      sqlite3_reset(s_.stmt_);
      sqlite3_clear_bindings(s_.stmt_);
    }
    Use(const Use&) = delete;
    Use& operator=(const Use&) = delete;

    Use& bind(std::int64_t v) { return check(sqlite3_bind_int64(s_.stmt_, ++next_, v)); }
    Use& bind(double v) { return check(sqlite3_bind_double(s_.stmt_, ++next_, v)); }
    Use& bind(const std::string& v) {
      return check(sqlite3_bind_text(s_.stmt_, ++next_, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
    }
    Use& bind(const char* v) { return bind(std::string(v)); }
    Use& blob(const void* data, std::size_t size) {
      return check(sqlite3_bind_blob(s_.stmt_, ++next_, data, static_cast<int>(size), SQLITE_TRANSIENT));
    }
    template <typename T>
    Use& bind(const std::optional<T>& v) {
      if (v) return bind(*v);
      return check(sqlite3_bind_null(s_.stmt_, ++next_));
    }
    Use& bind(const std::optional<RobotId>& v) { return bind(v ? std::optional<std::string>(v->str()) : std::nullopt); }

    // True while rows come; throws on error.
    bool step(const char* what);
    sqlite3_stmt* row() const { return s_.stmt_; }

   private:
    Use& check(int rc);
    Statement& s_;
    int next_ = 0;
  };

 private:
  sqlite3* db_;
  const std::filesystem::path& file_;  // the store's, which outlives its statements
  sqlite3_stmt* stmt_ = nullptr;
};

// Rolls back unless committed: an exception anywhere in a transaction leaves the file as it was.
class Transaction {
 public:
  Transaction(sqlite3* db, const std::function<void()>& begin, std::function<void()> commit)
      : db_(db), commit_(std::move(commit)) {
    begin();
  }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit() {
    commit_();
    done_ = true;
  }

 private:
  sqlite3* db_;
  std::function<void()> commit_;
  bool done_ = false;
};

// Column readers: NULL is std::nullopt.
std::optional<std::int64_t> opt_int(sqlite3_stmt* s, int col);
std::optional<double> opt_real(sqlite3_stmt* s, int col);
std::optional<std::string> opt_text(sqlite3_stmt* s, int col);
inline std::string text(sqlite3_stmt* s, int col) { return opt_text(s, col).value_or(std::string()); }

}  // namespace hmr::server::sqlite
