#pragma once
/// @file
/// The error of a refused design parameter, with the field, its value and the problem kept
/// apart so each caller names the field its own way: the library as "order", `derivlab` as
/// "--order", a service as `est.textproto: field "variant[0].order"`.

#include <functional>
#include <stdexcept>
#include <string>

namespace derivlab::estimator {

/// A design parameter the estimator cannot use. what() is Message() with the library's names,
/// e.g. "order 1 is below deriv 2".
class DesignError : public std::invalid_argument {
 public:
  /// Maps the library's name of a field ("deriv", "order", "n", "ts_s", "window_s", "at") to
  /// the caller's (a flag, a config field). An empty Namer keeps the library's names.
  using Namer = std::function<std::string(const std::string& field)>;

  /// `field` is refused with `value` (the number, or the text as written) because of `problem`.
  /// A problem that refers to a second field puts it last, as `other` with `other_value`:
  /// "order 1 is below deriv 2" is {"order", "1", "is below", "deriv", "2"}.
  DesignError(std::string field, std::string value, std::string problem, std::string other = "",
              std::string other_value = "");

  /// The library's name of the refused field.
  const std::string& field() const noexcept { return field_; }
  /// The refused value as text ("1", "0.3", "middle").
  const std::string& value() const noexcept { return value_; }
  /// What is wrong with the value, naming any second field with `name`: "is below --deriv 2".
  std::string Problem(const Namer& name = {}) const;
  /// The whole message with the fields named by `name`: "--order 1 is below --deriv 2".
  std::string Message(const Namer& name = {}) const;

 private:
  std::string field_, value_, problem_, other_, other_value_;
};

}  // namespace derivlab::estimator
