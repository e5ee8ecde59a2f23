// Unit tests of Expression (muparser 2.3.3): constants, variables, errors, copies, independent_of, operators, logs.
#include <gtest/gtest.h>

#include <optional>

#include <cmath>
#include <stdexcept>
#include <string>

#include "horizon/core/deck.hpp"
#include "horizon/core/errors.hpp"
#include "horizon/core/expression.hpp"

using horizon::Expression;

TEST(Expression, ConstantsPiAndE) {
  // Our pi and e are full double precision (muparser's own _pi is a truncated 3.141592653589).
  EXPECT_EQ(Expression("pi", {}).eval(), M_PI);
  EXPECT_EQ(Expression("e", {}).eval(), M_E);
  EXPECT_DOUBLE_EQ(Expression("sin(pi/2) + e^2", {}).eval(), 1.0 + M_E * M_E);
  // "e" as a constant does not break scientific notation.
  EXPECT_EQ(Expression("1e3", {}).eval(), 1000.0);
  EXPECT_EQ(Expression("2.5e-1*4", {}).eval(), 1.0);
}

TEST(Expression, VariablesInConstructorOrder) {
  Expression f("x^2 + 10*t - n", {"x", "t", "n"});
  EXPECT_DOUBLE_EQ(f({3.0, 0.5, 1.0}), 13.0);
  EXPECT_DOUBLE_EQ(f({0.0, 0.0, -2.0}), 2.0);
  f.set(0, 1.0);
  f.set(1, 0.0);
  f.set(2, 0.0);
  EXPECT_DOUBLE_EQ(f.eval(), 1.0);
  EXPECT_EQ(f.text(), "x^2 + 10*t - n");
  EXPECT_EQ(f.variables(), (std::vector<std::string>{"x", "t", "n"}));
}

TEST(Expression, UnknownVariableAndSyntaxErrorsThrowInvalidArgument) {
  EXPECT_THROW(Expression("x + y", {"x"}), std::invalid_argument);
  EXPECT_THROW(Expression("sin(x", {"x"}), std::invalid_argument);
  EXPECT_THROW(Expression("1 +* 2", {}), std::invalid_argument);
  EXPECT_THROW(Expression("nosuchfun(1)", {}), std::invalid_argument);
  EXPECT_THROW(Expression("", {"x"}), std::invalid_argument);
  EXPECT_THROW(Expression("   \t", {"x"}), std::invalid_argument);
  EXPECT_THROW(Expression("1, 2", {}), std::invalid_argument);  // a list, not one value
  EXPECT_THROW(Expression("\"text\"", {}), std::invalid_argument);  // strings only as function arguments
  EXPECT_THROW(Expression("3 % 2", {}), std::invalid_argument);  // no modulo operator in muparser
  EXPECT_THROW(Expression("!x", {"x"}), std::invalid_argument);  // no unary not either
  try {
    Expression("x + y", {"x"});
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("y"), std::string::npos) << e.what();  // muparser names the token
  }
}

TEST(Expression, CopiesAreIndependent) {
  Expression a("2*x", {"x"});
  a.set(0, 1.0);
  Expression b(a);
  b.set(0, 5.0);
  EXPECT_DOUBLE_EQ(a.eval(), 2.0);  // b's variable storage is its own
  EXPECT_DOUBLE_EQ(b.eval(), 10.0);
  Expression c("0", {"x"});
  c = b;
  c.set(0, -1.0);
  EXPECT_DOUBLE_EQ(c.eval(), -2.0);
  EXPECT_DOUBLE_EQ(b.eval(), 10.0);
  EXPECT_EQ(c.text(), "2*x");
  Expression moved(std::move(c));
  EXPECT_DOUBLE_EQ(moved({4.0}), 8.0);
}

TEST(Expression, IndependentOf) {
  Expression f("x*t + 1", {"x", "t", "n"});
  EXPECT_FALSE(f.independent_of("x"));
  EXPECT_FALSE(f.independent_of("t"));
  EXPECT_TRUE(f.independent_of("n"));
  EXPECT_TRUE(f.independent_of("not_a_variable"));
  EXPECT_TRUE(Expression("3", {"x"}).independent_of("x"));
  EXPECT_FALSE(Expression(Expression("x", {"x"})).independent_of("x"));  // survives a copy
}

// constant(): the value of an expression of no variable (a symmetry plane's zero flux, the lift's face data).
TEST(Expression, ConstantOnlyWithoutVariables) {
  EXPECT_EQ(Expression("2*3 - 6", {"x", "t"}).constant(), std::optional<double>(0.0));
  EXPECT_EQ(Expression("0.5", {"x"}).constant(), std::optional<double>(0.5));
  EXPECT_FALSE(Expression("0*x", {"x"}).constant().has_value());  // uses x, even if the value cannot change
  EXPECT_FALSE(Expression("t", {"x", "t"}).constant().has_value());
  EXPECT_FALSE(Expression(Expression("x", {"x"})).constant().has_value());  // survives a copy
}

TEST(Expression, TernaryComparisonsAndLogicalOperators) {
  Expression f("x < 0.5 ? 1 : 2", {"x"});
  EXPECT_EQ(f({0.25}), 1.0);
  EXPECT_EQ(f({0.75}), 2.0);
  Expression nested("x < 0 ? -1 : x == 0 ? 0 : 1", {"x"});  // right-associative
  EXPECT_EQ(nested({-3.0}), -1.0);
  EXPECT_EQ(nested({0.0}), 0.0);
  EXPECT_EQ(nested({3.0}), 1.0);
  Expression logic("(x > 0 && x < 1) || x == 5", {"x"});
  EXPECT_EQ(logic({0.5}), 1.0);
  EXPECT_EQ(logic({2.0}), 0.0);
  EXPECT_EQ(logic({5.0}), 1.0);
  EXPECT_EQ(Expression("i == 1 ? 10 : i != 2 ? 30 : 20", {"i"})({2.0}), 20.0);
  EXPECT_EQ(Expression("2 >= 2 && 3 <= 2", {}).eval(), 0.0);
  EXPECT_EQ(Expression("min(3, 1, 2) + max(1, 4) + sum(1, 2) + avg(2, 4)", {}).eval(), 1.0 + 4.0 + 3.0 + 3.0);
}

TEST(Expression, LnVersusLog10) {
  // muparser 2.3.3: ln and log are both the NATURAL logarithm; log10 and log2 are base 10 and 2.
  // (Older muparser documentation described log as base 10; 2.3.3 does not do that.) Decks from
  // papers that write log(x) for log10(x) must say log10.
  EXPECT_DOUBLE_EQ(Expression("ln(100)", {}).eval(), std::log(100.0));
  EXPECT_DOUBLE_EQ(Expression("log(100)", {}).eval(), std::log(100.0));
  EXPECT_DOUBLE_EQ(Expression("log10(100)", {}).eval(), 2.0);
  EXPECT_DOUBLE_EQ(Expression("log2(8)", {}).eval(), 3.0);
  EXPECT_DOUBLE_EQ(Expression("ln(e)", {}).eval(), 1.0);
}

TEST(Expression, NonFiniteResultsAreValuesNotErrors) {
  // Division by zero and sqrt(-1) parse; deciding what to do with inf/nan is the caller's business.
  EXPECT_TRUE(std::isinf(Expression("1/x", {"x"})({0.0})));
  EXPECT_TRUE(std::isnan(Expression("sqrt(x)", {"x"})({-1.0})));
}

TEST(Expression, ReadExpressionLocatesParseErrorsAtTheKey) {
  auto deck = horizon::Deck::from_string("a: 1\nf: \"x + q\"\ng: 2*x\n", "t.yaml");
  auto root = deck.root();
  EXPECT_DOUBLE_EQ(horizon::read_expression(root, "g", {"x"})({2.0}), 4.0);
  EXPECT_DOUBLE_EQ(horizon::read_expression(root, "a", {"x"})({2.0}), 1.0);  // a plain number is an expression too
  EXPECT_DOUBLE_EQ(horizon::read_expression(root, "h", {"x"}, "x/2")({2.0}), 1.0);
  try {
    (void)horizon::read_expression(root, "f", {"x"});
    FAIL() << "expected an InputError";
  } catch (const horizon::InputError& e) {
    std::string msg = e.what();
    EXPECT_EQ(msg.rfind("t.yaml:2: f: expression 'x + q' does not parse: ", 0), 0u) << msg;
    EXPECT_NE(msg.find("(variables: x)"), std::string::npos) << msg;
  }
}

namespace {
std::string parse_error(const std::string& text, const std::vector<std::string>& vars) {
  try {
    Expression e(text, vars);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "'" << text << "' parsed";
  return {};
}
}  // namespace

TEST(Expression, UnknownFunctionsAndNamesAreNamed) {
  const std::string f = parse_error("2*foo(x) + 1", {"x"});
  EXPECT_EQ(f.rfind("unknown function 'foo' (functions: abs, ", 0), 0u) << f;
  EXPECT_NE(f.find("sin"), std::string::npos) << f;
  EXPECT_EQ(parse_error("x + y", {"x"}), "unknown name 'y'");
  EXPECT_EQ(parse_error("1e5 * x + 2.5e-3 + yy", {"x"}), "unknown name 'yy'");  // exponents are not names
  EXPECT_EQ(parse_error("sin(x", {"x"}), "Missing parenthesis");               // muparser's own reason otherwise
}

TEST(Expression, LongExpressionsAreCutInMessages) {
  std::string text;
  for (int k = 0; k < 100000; ++k) text += "x+";
  text += "q";
  auto deck = horizon::Deck::from_string("f: \"" + text + "\"\n", "t.yaml");
  try {
    (void)horizon::read_expression(deck.root(), "f", {"x"});
    FAIL() << "expected an InputError";
  } catch (const horizon::InputError& e) {
    const std::string msg = e.what();
    EXPECT_LT(msg.size(), 600u) << msg.substr(0, 600);
    EXPECT_NE(msg.find("... (200001 characters)' does not parse: unknown name 'q'"), std::string::npos) << msg;
  }
}

TEST(Expression, GridCheckFindsTheFirstNonFinitePoint) {
  Expression e("1/(x - 0.5)", {"x"});
  auto fill = [](std::int64_t k, double* v) { v[0] = 0.25 * double(k); };
  auto bad = horizon::first_non_finite(e, 5, fill);
  ASSERT_TRUE(bad.has_value());
  EXPECT_EQ(bad->index, 2);
  EXPECT_TRUE(std::isinf(bad->value));
  EXPECT_FALSE(horizon::first_non_finite(e, 2, fill).has_value());
  auto deck = horizon::Deck::from_string("load: \"1/(x - 0.5)\"\n", "t.yaml");
  try {
    horizon::require_finite(deck.root(), "load", e, 5, fill,
                            [](std::int64_t k) { return "x = " + std::to_string(0.25 * double(k)); });
    FAIL() << "expected an InputError";
  } catch (const horizon::InputError& err) {
    EXPECT_EQ(std::string(err.what()), "t.yaml:1: load: expression '1/(x - 0.5)' gives inf (a division by zero or an "
                                       "overflow?) at x = 0.500000: every value must be finite");
  }
  EXPECT_NE(horizon::non_finite_value(std::nan("")).find("nan"), std::string::npos);
  EXPECT_EQ(horizon::non_finite_value(-INFINITY).rfind("-inf", 0), 0u);
}
