#include "hmr/validation.hpp"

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

}  // namespace hmr
