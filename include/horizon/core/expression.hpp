// User expressions (loads, sources, boundary values, exact solutions) compiled once with muparser.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace horizon {

class DeckNode;

/// A compiled scalar expression of named variables. Constants `pi` and `e` are predefined;
/// functions are muparser's (sin, cos, exp, ln, log10, sqrt, abs, min, max, `?:`, ...).
/// Construction parses and checks the expression; evaluation is then allocation-free.
/// Not thread-safe: give each thread its own copy (copies are independent).
class Expression {
 public:
  /// Throws std::invalid_argument with muparser's message when `text` does not parse
  /// or uses a variable outside `variables`.
  Expression(std::string text, std::vector<std::string> variables);
  Expression(const Expression& other);
  Expression& operator=(const Expression& other);
  Expression(Expression&&) noexcept;
  Expression& operator=(Expression&&) noexcept;
  ~Expression();

  /// Evaluates with values in the order of the constructor's `variables`.
  double operator()(const double* values) const;
  double operator()(std::initializer_list<double> values) const { return (*this)(values.begin()); }
  /// Sets variable i for the next eval().
  void set(std::size_t i, double value) const;
  double eval() const;

  const std::string& text() const { return text_; }
  const std::vector<std::string>& variables() const { return variables_; }
  /// True when the expression does not use variable `name` (lets callers hoist work).
  bool independent_of(const std::string& name) const;
  /// The value when the expression uses none of its variables (a constant), else nullopt.
  std::optional<double> constant() const;

 private:
  struct Impl;
  std::string text_;
  std::vector<std::string> variables_;
  std::unique_ptr<Impl> impl_;
};

/// Reads deck key `key` of `node` (a number or an expression string) and compiles it over
/// `variables`; a parse failure is an InputError located at the key.
Expression read_expression(const DeckNode& node, const std::string& key,
                           const std::vector<std::string>& variables);
Expression read_expression(const DeckNode& node, const std::string& key,
                           const std::vector<std::string>& variables, const std::string& fallback);

/// Where an expression is not finite on a grid: the index of the first such point and the value there.
struct NonFinite {
  std::int64_t index = -1;
  double value = 0;
};

/// Evaluates `expr` at points 0..count-1 of a grid, `fill(k, values)` writing the variable values of point k in the
/// order of expr.variables(); returns the first point where the value is NaN or +-inf (nullopt when none is).
std::optional<NonFinite> first_non_finite(const Expression& expr, std::int64_t count,
                                          const std::function<void(std::int64_t, double*)>& fill);

/// first_non_finite() as an InputError located at deck key `key` of `node`: "expression 'sqrt(-x)' gives nan (...)
/// at x = 0.25: every value must be finite"; `point(k)` says where point k is ("x = 0.25", "i = 3 (x = 0.25)").
void require_finite(const DeckNode& node, const std::string& key, const Expression& expr, std::int64_t count,
                    const std::function<void(std::int64_t, double*)>& fill,
                    const std::function<std::string(std::int64_t)>& point);

/// How a non-finite value reads in a message: "inf (a division by zero or an overflow?)", "nan (not a number: ...)".
std::string non_finite_value(double v);

}  // namespace horizon
