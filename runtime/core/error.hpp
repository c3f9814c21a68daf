// Errors: contract violations throw ContractError with file:line; expected
// failures a user can act on (bad file, missing camera) throw or return Error.
#pragma once

#include <fmt/format.h>

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

namespace hullcap {

// An expected failure with a message naming the file / field / line and what
// was expected. Thrown by parsers and loaders; caught at the CLI boundary.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// A broken programming contract (a bug). Carries file:line.
class ContractError : public std::logic_error {
 public:
  explicit ContractError(const std::string& what) : std::logic_error(what) {}
};

[[noreturn]] void throw_contract_error(const char* file, int line, const char* expr,
                                       const std::string& message);

// Minimal expected<T>: either a value or an error message.
template <typename T>
class Expected {
 public:
  Expected(T value) : v_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  static Expected failure(std::string message) { return Expected(ErrorTag{std::move(message)}); }
  [[nodiscard]] bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() {
    if (!ok()) throw Error(error());
    return std::get<0>(v_);
  }
  const T& value() const {
    if (!ok()) throw Error(error());
    return std::get<0>(v_);
  }
  T& operator*() { return value(); }
  T* operator->() { return &value(); }
  [[nodiscard]] const std::string& error() const { return std::get<1>(v_).message; }

 private:
  struct ErrorTag {
    std::string message;
  };
  explicit Expected(ErrorTag e) : v_(std::in_place_index<1>, std::move(e)) {}
  std::variant<T, ErrorTag> v_;
};

}  // namespace hullcap

// Checks a programming contract; throws hullcap::ContractError with file:line.
#define HULLCAP_CHECK(cond, ...)                                                                 \
  do {                                                                                           \
    if (!(cond))                                                                                 \
      ::hullcap::throw_contract_error(__FILE__, __LINE__, #cond, ::fmt::format("" __VA_ARGS__)); \
  } while (false)
