// muparser-backed Expression: parse once, evaluate many times.
#include "horizon/core/expression.hpp"

#include <muParser.h>

#include <cmath>
#include <stdexcept>

#include "horizon/core/deck.hpp"

namespace horizon {

struct Expression::Impl {
  mu::Parser parser;
  std::vector<double> values;
};

namespace {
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
    throw std::invalid_argument(e.GetMsg());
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

Expression read_expression(const DeckNode& node, const std::string& key,
                           const std::vector<std::string>& variables) {
  std::string text = node.scalar_text(key);
  try {
    return Expression(text, variables);
  } catch (const std::invalid_argument& e) {
    std::string vars;
    for (const auto& v : variables) vars += (vars.empty() ? "" : ", ") + v;
    node.fail_at(key, "expression '" + text + "' does not parse: " + e.what() +
                          " (variables: " + (vars.empty() ? "none" : vars) + ")");
  }
}

Expression read_expression(const DeckNode& node, const std::string& key,
                           const std::vector<std::string>& variables, const std::string& fallback) {
  if (!node.has(key)) (void)node.scalar_text(key, fallback);
  return read_expression(node, key, variables);
}

}  // namespace horizon
