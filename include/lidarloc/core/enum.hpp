#pragma once
/// @file
/// Enumerations with their names from one definition.
///
/// A status, stage or verdict enum is written once as a list of its values; the macro makes the
/// `enum class` (values 0, 1, 2, … in list order), `to_string(e)` (the value's own spelling, used
/// in tool output and reasons), `from_string(text, e)` (for configuration files and bindings) and
/// `enum_names(e)` (a span of every name, e.g. to bind the enum in Python). No name can drift from
/// its value, and no hand-written switch is left to forget a new value.
///
///   #define LIDARLOC_BEACON_STATUS(X) X(ok) X(invalid_params) X(empty_input)
///   LIDARLOC_ENUM(BeaconStatus, std::uint8_t, LIDARLOC_BEACON_STATUS)
///
/// Doc comments go on the list's lines (`X(no_pair) /* fewer than two stripe clusters */`) or
/// above the macro. Enums whose values are fixed by a wire format (a packet byte, ROS's −1/0/100
/// cell states) keep explicit values and a written switch instead.
///
/// Heap: none. Thread safety: everything here is constexpr data and pure functions.

#include <cstddef>
#include <cstring>

#include "lidarloc/core/span.hpp"

/// Expands to one enumerator of a LIDARLOC_ENUM list.
#define LIDARLOC_ENUM_VALUE_(name) name,
/// Expands to the string of one enumerator of a LIDARLOC_ENUM list.
#define LIDARLOC_ENUM_STRING_(name) #name,

/// Defines `enum class Name : Underlying` from LIST (an X-macro: LIST(X) calls X(value) per value)
/// together with to_string, from_string and enum_names in the enclosing namespace.
#define LIDARLOC_ENUM(Name, Underlying, LIST)                                                     \
  enum class Name : Underlying { LIST(LIDARLOC_ENUM_VALUE_) };                                   \
  inline ::lidarloc::Span<const char* const> enum_names(Name) {                                  \
    static constexpr const char* const names[] = {LIST(LIDARLOC_ENUM_STRING_)};                  \
    return {names, sizeof(names) / sizeof(names[0])};                                            \
  }                                                                                              \
  inline const char* to_string(Name value) {                                                     \
    const ::lidarloc::Span<const char* const> n = enum_names(Name{});                            \
    const std::size_t i = static_cast<std::size_t>(value);                                       \
    return i < n.size() ? n[i] : "unknown";                                                      \
  }                                                                                              \
  inline bool from_string(const char* text, Name& value) {                                       \
    const ::lidarloc::Span<const char* const> n = enum_names(Name{});                            \
    for (std::size_t i = 0; text != nullptr && i < n.size(); ++i)                                \
      if (std::strcmp(text, n[i]) == 0) {                                                        \
        value = static_cast<Name>(i);                                                            \
        return true;                                                                             \
      }                                                                                          \
    return false;                                                                                \
  }
