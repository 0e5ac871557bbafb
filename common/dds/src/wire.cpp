// Every conversion between hmr::msg and the C types of idl/hmr_fleet.idl, by member type: a
// message's members are walked by name (hmr/msg/fields.hpp), so a new message needs nothing here.
// Strings are C strings on the wire: an embedded '\0' cuts a std::string short.
#include "wire.hpp"

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace hmr::dds::detail {

namespace {

// ---- Enums: a value crosses as its ordinal. Each enum that travels is listed here with the
// IDL's enumerators beside its own, so the compiler checks both have them in the same order;
// a message member of an enum not listed fails to compile.

template <class E>
struct WireEnum;

template <class Pairs>
constexpr bool same_ordinals(const Pairs& pairs) {
  for (std::size_t i = 0; i < std::size(pairs); ++i)
    if (static_cast<std::size_t>(pairs[i].first) != i || static_cast<std::size_t>(pairs[i].second) != i) return false;
  return true;
}

#define HMR_WIRE_ENUM(E, CEnum, ...)                                 \
  template <>                                                        \
  struct WireEnum<E> {                                               \
    using C = CEnum;                                                 \
    static constexpr std::pair<E, CEnum> pairs[] = {__VA_ARGS__};    \
    static constexpr std::size_t count = std::size(pairs);           \
  };                                                                 \
  static_assert(same_ordinals(WireEnum<E>::pairs), #E " and " #CEnum \
                " must list their enumerators in the same order, each beside its IDL twin")

HMR_WIRE_ENUM(TimeConstraint, hmr_msg_TimeConstraint,  //
              {TimeConstraint::hard, hmr_msg_HARD}, {TimeConstraint::soft, hmr_msg_SOFT});
HMR_WIRE_ENUM(Priority, hmr_msg_Priority,  //
              {Priority::routine, hmr_msg_ROUTINE}, {Priority::urgent, hmr_msg_URGENT}, {Priority::stat, hmr_msg_STAT});
HMR_WIRE_ENUM(Infeasibility, hmr_msg_Infeasibility,  //
              {Infeasibility::none, hmr_msg_FEASIBLE}, {Infeasibility::type, hmr_msg_TYPE_NOT_SERVED},
              {Infeasibility::capacity, hmr_msg_CAPACITY}, {Infeasibility::energy, hmr_msg_ENERGY},
              {Infeasibility::deadline, hmr_msg_DEADLINE});
HMR_WIRE_ENUM(msg::AwardState, hmr_msg_AwardState,  //
              {msg::AwardState::ASSIGNED, hmr_msg_ASSIGNED}, {msg::AwardState::REJECTED, hmr_msg_REJECTED});
HMR_WIRE_ENUM(TaskEventKind, hmr_msg_TaskEventKind,  //
              {TaskEventKind::picked_up, hmr_msg_PICKED_UP}, {TaskEventKind::delivered, hmr_msg_DELIVERED},
              {TaskEventKind::charge_start, hmr_msg_CHARGE_START}, {TaskEventKind::charge_end, hmr_msg_CHARGE_END},
              {TaskEventKind::dropped, hmr_msg_DROPPED}, {TaskEventKind::robot_failed, hmr_msg_ROBOT_FAILED});
HMR_WIRE_ENUM(RobotStatus, hmr_msg_RobotStatus,  //
              {RobotStatus::free, hmr_msg_FREE}, {RobotStatus::busy, hmr_msg_BUSY},
              {RobotStatus::charging, hmr_msg_CHARGING}, {RobotStatus::failed, hmr_msg_FAILED});
HMR_WIRE_ENUM(msg::MotionGoal, hmr_msg_MotionGoal,  //
              {msg::MotionGoal::HOLD, hmr_msg_HOLD}, {msg::MotionGoal::FOLLOW, hmr_msg_FOLLOW},
              {msg::MotionGoal::CHARGE, hmr_msg_CHARGE});
#undef HMR_WIRE_ENUM

// The ordinal of an enum value of either side; one the other side does not have is refused
// (Cyclone refuses to send an enum value out of the IDL's range anyway, and drops one received).
template <class E, class Value>
std::size_t ordinal(Value value) {
  const auto i = static_cast<std::size_t>(value);
  if (i >= WireEnum<E>::count)
    throw std::out_of_range("hmr::dds: " + std::to_string(static_cast<long long>(value)) +
                            " is not an enumerator of the IDL's enum");
  return i;
}

// ---- Members by type

template <class T>
inline constexpr bool is_vector = false;
template <class T, class A>
inline constexpr bool is_vector<std::vector<T, A>> = true;

// A number crosses as it is: its C member must have the same representation.
template <class T, class C>
inline constexpr bool same_number =
    std::is_arithmetic_v<T> &&
    (std::is_same_v<T, C> || (std::is_integral_v<T> && std::is_integral_v<C> && sizeof(T) == sizeof(C) &&
                              std::is_signed_v<T> == std::is_signed_v<C> && !std::is_same_v<T, bool> &&
                              !std::is_same_v<C, bool>));

// A C struct must have as many members as the hmr::msg struct lists: an IDL member missing from
// messages.hpp would otherwise stay zero on every sample. (Names are matched by the visit.)
template <class T, class C>
constexpr void check_struct() {
  static_assert(msg::detail::member_count<C>() == msg::Fields<T>::count,
                "the IDL struct and its hmr::msg struct in messages.hpp have different members");
}

template <class T, class C>
void copy_to_c(const T& in, C& out) {
  if constexpr (std::is_same_v<T, std::string>) {
    static_assert(std::is_same_v<C, char*>, "a std::string member is an IDL string");
    out = dds_string_dup(in.c_str());
  } else if constexpr (std::is_enum_v<T>) {
    static_assert(std::is_same_v<C, typename WireEnum<T>::C>, "an enum member travels as its IDL twin");
    out = static_cast<C>(ordinal<T>(in));
  } else if constexpr (is_vector<T>) {
    using Element = std::remove_pointer_t<decltype(out._buffer)>;
    const auto n = static_cast<std::uint32_t>(in.size());
    out._maximum = out._length = n;
    // dds_alloc zeroes: should an element fail half-way, dds_sample_free still frees only what was set.
    out._buffer = n ? static_cast<Element*>(dds_alloc(n * sizeof(Element))) : nullptr;
    out._release = true;  // dds_sample_free releases the buffer
    for (std::uint32_t i = 0; i < n; ++i) copy_to_c(in[i], out._buffer[i]);
  } else if constexpr (msg::HasFields<T>) {
    check_struct<T, C>();
    msg::Fields<T>::visit(in, out, [](const char*, const auto& from, auto& to) { copy_to_c(from, to); });
  } else {
    static_assert(same_number<T, C>, "a number member has the IDL's width and signedness");
    out = in;
  }
}

template <class T, class C>
void copy_from_c(const C& in, T& out) {
  if constexpr (std::is_same_v<T, std::string>) {
    static_assert(std::is_same_v<C, char*>, "a std::string member is an IDL string");
    out = in ? std::string(in) : std::string();
  } else if constexpr (std::is_enum_v<T>) {
    static_assert(std::is_same_v<C, typename WireEnum<T>::C>, "an enum member travels as its IDL twin");
    out = static_cast<T>(ordinal<T>(in));
  } else if constexpr (is_vector<T>) {
    out.resize(in._length);
    for (std::uint32_t i = 0; i < in._length; ++i) copy_from_c(in._buffer[i], out[i]);
  } else if constexpr (msg::HasFields<T>) {
    check_struct<T, C>();
    msg::Fields<T>::visit(in, out, [](const char*, const auto& from, auto& to) { copy_from_c(from, to); });
  } else {
    static_assert(same_number<T, C>, "a number member has the IDL's width and signedness");
    out = in;
  }
}

}  // namespace

#define HMR_DDS_WIRE_CONVERSIONS(M)                                                       \
  void Wire<msg::M>::to_c(const msg::M& in, C& out) { copy_to_c(in, out); }              \
  msg::M Wire<msg::M>::from_c(const C& in) {                                              \
    msg::M out;                                                                           \
    copy_from_c(in, out);                                                                 \
    return out;                                                                           \
  }
HMR_MESSAGE_TOPICS(HMR_DDS_WIRE_CONVERSIONS)
#undef HMR_DDS_WIRE_CONVERSIONS

}  // namespace hmr::dds::detail
