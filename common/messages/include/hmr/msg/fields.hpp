// Member lists for plain structs, so code can visit every member of a message by name instead
// of spelling each one out: the wire conversion (common/dds/src/wire.cpp) and the generic
// round-trip test do. A struct's list comes right after it, in hmr/msg/messages.hpp:
//
//   HMR_MESSAGE_FIELDS(Waypoint, x, y)
//
// defines Fields<Waypoint>, whose visit(a, b, f) calls f("x", a.x, b.x) then f("y", a.y, b.y)
// for any two structs a and b having those members (a Waypoint and idlc's hmr_msg_Waypoint).
// It fails to compile when the list does not name every member of the struct exactly once.
#pragma once

#include <array>
#include <cstddef>
#include <string_view>
#include <utility>

namespace hmr::msg {

// Specialized by HMR_MESSAGE_FIELDS for every struct that has a member list.
template <class T>
struct Fields;

template <class T>
concept HasFields = requires { Fields<T>::count; };

namespace detail {

// Converts to anything: T{AnyMember{}, ...} is valid for as many initializers as T has members.
struct AnyMember {
  template <class T>
  operator T() const;  // never called: only used in unevaluated requires-expressions
};

template <class T, std::size_t... I>
constexpr bool initializable_with(std::index_sequence<I...>) {
  return requires { T{(void(I), AnyMember{})...}; };
}

// The number of members of the aggregate T (no base classes, no arrays).
template <class T, std::size_t N = 0>
constexpr std::size_t member_count() {
  if constexpr (initializable_with<T>(std::make_index_sequence<N + 1>{}))
    return member_count<T, N + 1>();
  else
    return N;
}

template <std::size_t N>
constexpr bool all_distinct(const std::array<std::string_view, N>& names) {
  for (std::size_t i = 0; i < N; ++i)
    for (std::size_t j = i + 1; j < N; ++j)
      if (names[i] == names[j]) return false;
  return true;
}

}  // namespace detail
}  // namespace hmr::msg

// HMR_FOR_EACH(m, a, b, c) expands to m(a) m(b) m(c), for up to 64 arguments: each of
// HMR_EXPAND's 64 rescans lets one more HMR_FOR_EACH_AGAIN expand (the __VA_OPT__ recursion idiom).
#define HMR_EXPAND(...) HMR_EXPAND3(HMR_EXPAND3(HMR_EXPAND3(HMR_EXPAND3(__VA_ARGS__))))
#define HMR_EXPAND3(...) HMR_EXPAND2(HMR_EXPAND2(HMR_EXPAND2(HMR_EXPAND2(__VA_ARGS__))))
#define HMR_EXPAND2(...) HMR_EXPAND1(HMR_EXPAND1(HMR_EXPAND1(HMR_EXPAND1(__VA_ARGS__))))
#define HMR_EXPAND1(...) __VA_ARGS__
#define HMR_FOR_EACH(macro, ...) __VA_OPT__(HMR_EXPAND(HMR_FOR_EACH_STEP(macro, __VA_ARGS__)))
#define HMR_FOR_EACH_STEP(macro, first, ...) macro(first) __VA_OPT__(HMR_FOR_EACH_AGAIN HMR_PARENS(macro, __VA_ARGS__))
#define HMR_FOR_EACH_AGAIN() HMR_FOR_EACH_STEP
#define HMR_PARENS ()

#define HMR_FIELD_NAME(member) std::string_view(#member),
#define HMR_FIELD_VISIT(member) f(#member, a.member, b.member);
#define HMR_FIELD_TOUCH(member) (void)t.member;

// Lists every member of struct T (in declaration order, for the reader: what is checked is that
// each member is named exactly once). At namespace hmr::msg scope.
#define HMR_MESSAGE_FIELDS(T, ...)                                                               \
  template <>                                                                                    \
  struct Fields<T> {                                                                             \
    static constexpr std::array names{HMR_FOR_EACH(HMR_FIELD_NAME, __VA_ARGS__)};                 \
    static constexpr std::size_t count = names.size();                                           \
    template <class A, class B, class F>                                                         \
    static void visit(A& a, B& b, F&& f) {                                                       \
      HMR_FOR_EACH(HMR_FIELD_VISIT, __VA_ARGS__)                                                 \
    }                                                                                            \
    /* not a template: compiled here, so a name that is not a member of T fails at once */       \
    static void names_are_members(const T& t) { HMR_FOR_EACH(HMR_FIELD_TOUCH, __VA_ARGS__) }     \
  };                                                                                             \
  static_assert(detail::all_distinct(Fields<T>::names),                                          \
                "HMR_MESSAGE_FIELDS(" #T ") names a member twice");                              \
  static_assert(detail::member_count<T>() == Fields<T>::count,                                   \
                "HMR_MESSAGE_FIELDS(" #T ") must name every member of " #T)
