#include "sqlite_statement.hpp"

namespace hmr::server::sqlite {

sqlite3* open(const std::filesystem::path& file) {
  sqlite3* db = nullptr;
  const std::string name = file.string();
  if (sqlite3_open_v2(name.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr) !=
      SQLITE_OK) {
    const std::string why = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close_v2(db);
    throw StoreError("cannot open database " + name + ": " + why);
  }
  try {
    sqlite3_extended_result_codes(db, 1);
    // Another process (the sqlite3 shell, a token command) may briefly hold a lock: wait rather than fail.
    sqlite3_busy_timeout(db, 5000);
    exec(db, file, "PRAGMA journal_mode = WAL", "switching to WAL");
    exec(db, file, "PRAGMA synchronous = FULL", "setting synchronous");
  } catch (...) {
    sqlite3_close_v2(db);
    throw;
  }
  return db;
}

void exec(sqlite3* db, const std::filesystem::path& file, const char* sql, const std::string& what) {
  char* error = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &error) != SQLITE_OK) {
    const std::string message = error ? error : sqlite3_errmsg(db);
    sqlite3_free(error);
    throw StoreError(file.string() + ": " + what + ": " + message);
  }
}

int user_version(sqlite3* db, const std::filesystem::path& file) {
  int version = -1;
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db, "PRAGMA user_version", -1, &s, nullptr) != SQLITE_OK)
    throw StoreError(file.string() + ": reading the schema version: " + sqlite3_errmsg(db));
  if (sqlite3_step(s) == SQLITE_ROW) version = sqlite3_column_int(s, 0);
  sqlite3_finalize(s);
  return version;
}

bool empty(sqlite3* db) {
  sqlite3_stmt* t = nullptr;
  sqlite3_prepare_v2(db, "SELECT COUNT(*) FROM sqlite_schema", -1, &t, nullptr);
  const bool none = t && sqlite3_step(t) == SQLITE_ROW && sqlite3_column_int(t, 0) == 0;
  sqlite3_finalize(t);
  return none;
}

Statement::Statement(sqlite3* db, const std::string& sql, const std::filesystem::path& file) : db_(db), file_(file) {
  if (sqlite3_prepare_v3(db, sql.c_str(), -1, SQLITE_PREPARE_PERSISTENT, &stmt_, nullptr) != SQLITE_OK)
    throw StoreError(file.string() + ": cannot prepare '" + sql + "': " + sqlite3_errmsg(db));
}

bool Statement::Use::step(const char* what) {
  const int rc = sqlite3_step(s_.stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  throw StoreError(s_.file_.string() + ": " + what + ": " + sqlite3_errmsg(s_.db_));
}

Statement::Use& Statement::Use::check(int rc) {
  if (rc != SQLITE_OK) throw StoreError(s_.file_.string() + ": cannot bind a value: " + sqlite3_errmsg(s_.db_));
  return *this;
}

std::optional<std::int64_t> opt_int(sqlite3_stmt* s, int col) {
  if (sqlite3_column_type(s, col) == SQLITE_NULL) return std::nullopt;
  return sqlite3_column_int64(s, col);
}
std::optional<double> opt_real(sqlite3_stmt* s, int col) {
  if (sqlite3_column_type(s, col) == SQLITE_NULL) return std::nullopt;
  return sqlite3_column_double(s, col);
}
std::optional<std::string> opt_text(sqlite3_stmt* s, int col) {
  const unsigned char* text = sqlite3_column_text(s, col);
  if (!text) return std::nullopt;
  return std::string(reinterpret_cast<const char*>(text), static_cast<std::size_t>(sqlite3_column_bytes(s, col)));
}

}  // namespace hmr::server::sqlite
