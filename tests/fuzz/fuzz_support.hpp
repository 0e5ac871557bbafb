// Shared by the fuzz targets: the shipped fleet and map every target checks input against, and
// a reader that cuts one fuzz input into the parts a target needs (no clang-only header: the
// targets also build with g++, as the corpus regression tests).
#pragma once

#include <cstddef>
#include <algorithm>
#include <bit>
#include <cstdint>
#include <string>
#include <string_view>

#include "../shipped_data.hpp"

namespace hmr::fuzz {

inline const Fleet& fleet() { return test::shipped_fleet(); }
inline const Map& map() { return test::shipped_map(); }

// Takes the input front to back: numbers of fixed width, then parts up to a separator.
class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) : rest_(reinterpret_cast<const char*>(data), size) {}
  // The bytes up to the next "\n--\n" (all the rest when there is none).
  std::string part() {
    const auto cut = rest_.find("\n--\n");
    std::string out(rest_.substr(0, cut));
    rest_ = cut == std::string_view::npos ? std::string_view() : rest_.substr(cut + 4);
    return out;
  }
  template <class T>
  T number() {
    T value{};
    for (std::size_t i = 0; i < sizeof(T) && !rest_.empty(); ++i) {
      value = static_cast<T>((static_cast<std::uint64_t>(value) << 8) | static_cast<unsigned char>(rest_.front()));
      rest_.remove_prefix(1);
    }
    return value;
  }
  double real() { return std::bit_cast<double>(number<std::uint64_t>()); }
  // A short string: a length byte, then that many bytes.
  std::string text() {
    const std::size_t wanted = number<std::uint8_t>();  // first: it takes a byte of rest_
    const std::size_t n = std::min(wanted, rest_.size());
    std::string out(rest_.substr(0, n));
    rest_.remove_prefix(n);
    return out;
  }
  bool empty() const { return rest_.empty(); }

 private:
  std::string_view rest_;
};

}  // namespace hmr::fuzz
