// muparser-backed Expression: parse once, evaluate many times.
#include "horizon/core/expression.hpp"

#include <muParser.h>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

#include "horizon/core/deck.hpp"
#include "horizon/core/text.hpp"

namespace horizon {

struct Expression::Impl {
  mu::Parser parser;
  std::vector<double> values;
};

namespace {
bool name_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// A clearer reason than muparser's "Unexpected token ..." when the text uses a name muparser does not know:
// "unknown function 'foo'" (with the functions there are) or "unknown name 'y'" ("" when every name is known).
std::string unknown_name(const mu::Parser& p, const std::string& text, const std::vector<std::string>& vars) {
  const auto& funs = p.GetFunDef();
  const auto& consts = p.GetConst();
  for (std::size_t i = 0; i < text.size();) {
    if (!name_char(text[i])) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < text.size() && name_char(text[j])) ++j;
    const std::string name = text.substr(i, j - i);
    // Digits start a number (1e5, 2.5): a name only when it starts with a letter or '_' and does not continue one.
    const bool number = std::isdigit(static_cast<unsigned char>(text[i])) || (i > 0 && text[i - 1] == '.');
    i = j;
    if (number) continue;
    std::size_t k = j;
    while (k < text.size() && std::isspace(static_cast<unsigned char>(text[k]))) ++k;
    const bool call = k < text.size() && text[k] == '(';
    if (call && !funs.count(name)) {
      std::vector<std::string> known;
      for (const auto& f : funs) known.push_back(f.first);
      return fmt::format("unknown function '{}' (functions: {})", printable(name, 40), fmt::join(known, ", "));
    }
    if (!call && !consts.count(name) && std::find(vars.begin(), vars.end(), name) == vars.end() && !funs.count(name))
      return fmt::format("unknown name '{}'", printable(name, 40));
  }
  return {};
}

template <class Impl>
void build(Impl& impl, const std::string& text, const std::vector<std::string>& vars) {
  impl.values.assign(vars.size(), 0.0);
  try {
    impl.parser.DefineConst("pi", M_PI);
    impl.parser.DefineConst("e", M_E);
    for (std::size_t i = 0; i < vars.size(); ++i) impl.parser.DefineVar(vars[i], &impl.values[i]);
    impl.parser.SetExpr(text);
    // Force parsing now so that syntax errors and unknown variables surface at load time.
    (void)impl.parser.Eval();
    if (impl.parser.GetNumResults() != 1)
      throw std::invalid_argument("expected a single expression, got a comma-separated list");
  } catch (const mu::Parser::exception_type& e) {
    std::string why = unknown_name(impl.parser, text, vars);
    throw std::invalid_argument(why.empty() ? printable(e.GetMsg(), 2 * kMaxEchoedText) : why);
  }
}
}  // namespace

Expression::Expression(std::string text, std::vector<std::string> variables)
    : text_(std::move(text)), variables_(std::move(variables)), impl_(std::make_unique<Impl>()) {
  if (text_.find_first_not_of(" \t\r\n") == std::string::npos)
    throw std::invalid_argument("empty expression");
  build(*impl_, text_, variables_);
}

Expression::Expression(const Expression& other)
    : text_(other.text_), variables_(other.variables_), impl_(std::make_unique<Impl>()) {
  build(*impl_, text_, variables_);
}

Expression& Expression::operator=(const Expression& other) {
  if (this != &other) {
    Expression copy(other);
    *this = std::move(copy);
  }
  return *this;
}

Expression::Expression(Expression&&) noexcept = default;
Expression& Expression::operator=(Expression&&) noexcept = default;
Expression::~Expression() = default;

void Expression::set(std::size_t i, double value) const { impl_->values[i] = value; }

double Expression::eval() const { return impl_->parser.Eval(); }

double Expression::operator()(const double* values) const {
  for (std::size_t i = 0; i < impl_->values.size(); ++i) impl_->values[i] = values[i];
  return impl_->parser.Eval();
}

bool Expression::independent_of(const std::string& name) const {
  const auto& used = impl_->parser.GetUsedVar();
  return used.find(name) == used.end();
}

std::optional<double> Expression::constant() const {
  if (!impl_->parser.GetUsedVar().empty()) return std::nullopt;
  const std::vector<double> zero(variables_.size(), 0.0);
  return (*this)(zero.data());
}

Expression read_expression(const DeckNode& node, const std::string& key,
                           const std::vector<std::string>& variables) {
  std::string text = node.scalar_text(key);
  try {
    return Expression(text, variables);
  } catch (const std::invalid_argument& e) {
    std::string vars;
    for (const auto& v : variables) vars += (vars.empty() ? "" : ", ") + v;
    node.fail_at(key, "expression '" + printable(text) + "' does not parse: " + e.what() +
                          " (variables: " + (vars.empty() ? "none" : vars) + ")");
  }
}

Expression read_expression(const DeckNode& node, const std::string& key,
                           const std::vector<std::string>& variables, const std::string& fallback) {
  if (!node.has(key)) (void)node.scalar_text(key, fallback);
  return read_expression(node, key, variables);
}

std::string non_finite_value(double v) {
  if (std::isnan(v)) return "nan (not a number: e.g. sqrt or ln of a negative number, 0/0)";
  return fmt::format("{} (a division by zero or an overflow?)", v > 0 ? "inf" : "-inf");
}

std::optional<NonFinite> first_non_finite(const Expression& expr, std::int64_t count,
                                          const std::function<void(std::int64_t, double*)>& fill) {
  std::vector<double> values(expr.variables().size(), 0.0);
  for (std::int64_t k = 0; k < count; ++k) {
    fill(k, values.data());
    const double v = expr(values.data());
    if (!std::isfinite(v)) return NonFinite{k, v};
  }
  return std::nullopt;
}

void require_finite(const DeckNode& node, const std::string& key, const Expression& expr, std::int64_t count,
                    const std::function<void(std::int64_t, double*)>& fill,
                    const std::function<std::string(std::int64_t)>& point) {
  if (auto bad = first_non_finite(expr, count, fill))
    node.fail_at(key, fmt::format("expression '{}' gives {} at {}: every value must be finite", printable(expr.text()),
                                  non_finite_value(bad->value), point(bad->index)));
}

}  // namespace horizon
