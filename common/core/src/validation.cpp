#include "hmr/validation.hpp"

#include <fstream>

#include <nlohmann/json.hpp>

namespace hmr {

namespace {
std::string describe(const std::string& source, const std::vector<FieldError>& errors) {
  std::string text = source + ": " + std::to_string(errors.size()) + (errors.size() == 1 ? " error" : " errors");
  for (const auto& e : errors) text += "\n  " + e.field + ": " + e.reason;
  return text;
}
}  // namespace

ValidationError::ValidationError(std::string source, std::vector<FieldError> errors)
    : std::runtime_error(describe(source, errors)), source_(std::move(source)), errors_(std::move(errors)) {}

nlohmann::json read_json_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw ValidationError(path.string(), {{"(file)", "cannot be opened"}});
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw ValidationError(path.string(), {{"(document)", std::string("is not valid JSON: ") + e.what()}});
  }
}

}  // namespace hmr
