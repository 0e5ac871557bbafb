#include "hmr/server/trace_file.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace hmr::server {

nlohmann::json to_json(const TraceEntry& entry) {
  nlohmann::json j = hmr::to_json(entry.record);
  j["seq"] = entry.seq;
  return j;
}

TraceFile::TraceFile(const std::filesystem::path& file, const RequestStore& store) : file_(file) {
  bool ends_with_newline = true;
  {
    std::ifstream in(file);
    std::string line;
    while (std::getline(in, line)) {
      ends_with_newline = !in.eof();
      if (line.empty()) continue;
      // A line cut short by a crash does not parse; the ones before it tell where we are.
      const auto j = nlohmann::json::parse(line, nullptr, false);
      if (j.is_object() && j.contains("seq") && j["seq"].is_number_integer()) last_seq_ = j["seq"].get<std::int64_t>();
    }
  }
  out_.open(file, std::ios::app);
  if (!out_) throw std::runtime_error("cannot write trace file " + file.string() + ": " + std::strerror(errno));
  if (!ends_with_newline) out_ << '\n';
  constexpr std::size_t kBatch = 10000;
  for (auto batch = store.trace(last_seq_, kBatch); !batch.empty(); batch = store.trace(last_seq_, kBatch))
    for (const TraceEntry& e : batch) append(e);
  out_.flush();
}

void TraceFile::append(const TraceEntry& entry) {
  if (!out_.is_open() || entry.seq <= last_seq_) return;
  // Replace, not throw: names and reasons come from the fleet's messages.
  out_ << to_json(entry).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
  out_.flush();
  if (!out_) throw std::runtime_error("cannot write trace file " + file_.string());
  last_seq_ = entry.seq;
}

}  // namespace hmr::server
