// The JSON Lines copy of the trace (--trace FILE): the lines of docs/trace.md plus `seq`, one
// per committed change, flushed per line so `tail -f` follows the fleet live. The database
// stays the record: on open, lines the database holds and the file lacks (the server died
// between commit and write, or the file was truncated) are appended, so the file catches up.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>

#include <nlohmann/json_fwd.hpp>

#include "hmr/server/request_store.hpp"

namespace hmr::server {

// A trace line as the file and GET /api/v1/trace give it: to_json(record) plus "seq".
nlohmann::json to_json(const TraceEntry& entry);

class TraceFile {
 public:
  TraceFile() = default;  // writes nothing
  // Opens for appending and catches up with `store`. Throws std::runtime_error naming the file.
  TraceFile(const std::filesystem::path& file, const RequestStore& store);

  bool enabled() const { return out_.is_open(); }
  // Lines must come in seq order; older ones (already in the file) are skipped.
  void append(const TraceEntry& entry);
  std::int64_t last_seq() const { return last_seq_; }

 private:
  std::filesystem::path file_;
  std::ofstream out_;
  std::int64_t last_seq_ = 0;
};

}  // namespace hmr::server
