// Input errors that name the offending field, so a user (HTTP client, config author) can fix
// every problem in one go instead of one per round trip.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace hmr {

struct FieldError {
  std::string field;   // JSON path of the field, e.g. "classes[2].speed_mps" or "deadline"
  std::string reason;  // why it was refused, in plain words
  bool operator==(const FieldError&) const = default;
};

class ValidationError : public std::runtime_error {
 public:
  ValidationError(std::string source, std::vector<FieldError> errors);
  const std::string& source() const { return source_; }
  const std::vector<FieldError>& errors() const { return errors_; }

 private:
  std::string source_;
  std::vector<FieldError> errors_;
};

// The JSON document in `path` (a fleet or scenario file); a ValidationError naming the file when
// it cannot be opened or is not JSON.
nlohmann::json read_json_file(const std::filesystem::path& path);

}  // namespace hmr
