#pragma once
// The number of members of an aggregate struct, found by aggregate initialisation: the largest N
// for which T{any, ..., any} (N initialisers) compiles, where `any` converts to every type. C++17
// has no reflection; tests use this to check that a struct's VisitFields
// (safelane/core/fields.hpp) names every member. Valid for aggregates without base classes and
// without C-array members (an array takes one initialiser per element): the structs it checks.
#include <cstddef>
#include <type_traits>
#include <utility>

namespace safelane::test {

namespace detail {
struct AnyValue {
  template <typename T>
  operator T() const;  // declared only: used in unevaluated contexts
};

template <typename T, typename Indices, typename = void>
struct BraceInitialisable : std::false_type {};
template <typename T, std::size_t... I>
struct BraceInitialisable<T, std::index_sequence<I...>, std::void_t<decltype(T{(void(I), AnyValue{})...})>>
    : std::true_type {};
}  // namespace detail

template <typename T, std::size_t N = 0>
constexpr std::size_t AggregateFieldCount() {
  static_assert(std::is_aggregate_v<T>, "counts the members of aggregates only");
  if constexpr (detail::BraceInitialisable<T, std::make_index_sequence<N + 1>>::value)
    return AggregateFieldCount<T, N + 1>();
  else
    return N;
}

}  // namespace safelane::test
