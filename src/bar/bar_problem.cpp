// The bar problem: deck reading (n/m/horizon derivation, expressions), studies, error norms, outputs.
#include "horizon/bar/bar_problem.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

#include "horizon/bar/bar_solver.hpp"
#include "horizon/core/expression.hpp"
#include "horizon/core/output.hpp"

namespace horizon {
namespace {

using bar::BarSpec;
using bar::End;
using bar::EndType;

// Variables of the user expressions (documented in docs/bar.md).
const std::vector<std::string> kLoadVars = {"x", "h", "delta", "delta_v", "i", "n", "m", "L", "length", "EA"};
const std::vector<std::string> kExactVars = {"x", "h", "delta", "n", "m", "L", "length", "EA"};
const std::vector<std::string> kBoundaryVars = {"h", "delta", "n", "m", "L", "length", "EA"};
const std::vector<std::string> kIndexVars = {"n", "m"};

struct Resolution {
  int n = 0;
  int m = 0;
  double horizon = 0;
};

struct EndSpec {
  EndType type;
  Expression value;
};

struct ErrorSpec {
  std::string metric = "relative";  // relative | absolute | signed_relative
  Expression from{"1", kIndexVars};
  Expression to{"n", kIndexVars};
};

int as_index(double v, const char* what, const DeckNode& node, const std::string& key) {
  double r = std::round(v);
  if (std::abs(v - r) > 1e-9 * std::max(1.0, std::abs(v)) || std::abs(r) > 1e9)
    node.fail_at(key, fmt::format("{} = {} is not an integer", what, v));
  return static_cast<int>(r);
}

class BarProblem final : public Problem {
 public:
  explicit BarProblem(const DeckNode& root) { read(root); }

  std::filesystem::path output_dir() const override { return out_dir_; }

  nlohmann::json run(const OutputDir& out, const RunOptions& options) override;

 private:
  void read(const DeckNode& root);
  Resolution resolve(std::optional<double> n, std::optional<double> m, std::optional<double> horizon,
                     const DeckNode& at, const std::string& key) const;
  nlohmann::json run_one(const Resolution& r, const OutputDir& out, const std::string& csv_name) const;

  bar::Method method_ = bar::Method::vhm;
  double length_ = 1, EA_ = 1;
  bool full_system_ = false;
  std::optional<double> n_, m_, horizon_;
  Resolution base_;
  std::optional<Expression> load_;
  std::optional<EndSpec> left_, right_;
  std::optional<Expression> exact_;
  ErrorSpec error_;
  std::string vary_;
  std::vector<Resolution> study_;
  std::vector<double> study_values_;
  std::filesystem::path out_dir_;
};

Resolution BarProblem::resolve(std::optional<double> n, std::optional<double> m, std::optional<double> horizon,
                               const DeckNode& at, const std::string& key) const {
  Resolution r;
  const double L = length_;
  if (method_ == bar::Method::llem && n && !m && !horizon) m = 1.0;
  int given = int(n.has_value()) + int(m.has_value()) + int(horizon.has_value());
  if (given < 2)
    at.fail_at(key, "give two of bar.n, bar.m and bar.horizon (the third is derived)");
  if (n && m) {
    r.n = as_index(*n, "n", at, key);
    r.m = as_index(*m, "m", at, key);
    r.horizon = r.m * L / r.n;
    if (horizon && std::abs(*horizon - r.horizon) > 1e-9 * r.horizon)
      at.fail_at(key, fmt::format("inconsistent: horizon = {} but m*length/n = {}", *horizon, r.horizon));
  } else if (m && horizon) {
    r.m = as_index(*m, "m", at, key);
    if (!(*horizon > 0)) at.fail_at(key, "horizon must be > 0");
    r.n = as_index(r.m * L / *horizon, "n = m*length/horizon", at, key);
    r.horizon = *horizon;
  } else {
    r.n = as_index(*n, "n", at, key);
    if (!(*horizon > 0)) at.fail_at(key, "horizon must be > 0");
    r.m = as_index(*horizon * r.n / L, "m = horizon*n/length", at, key);
    r.horizon = *horizon;
  }
  if (r.n < 2) at.fail_at(key, fmt::format("n = {}: the bar needs at least 2 intervals", r.n));
  if (r.m < 1) at.fail_at(key, fmt::format("m = {}: expected an integer >= 1", r.m));
  if (r.n > 100000000) at.fail_at(key, fmt::format("n = {} is too large (at most 1e8)", r.n));
  if (method_ != bar::Method::llem && r.m > r.n)
    at.fail_at(key, fmt::format("the horizon ({}) is longer than the bar (m = {} > n = {})", r.horizon, r.m, r.n));
  return r;
}

void BarProblem::read(const DeckNode& root) {
  DeckNode b = root.child("bar");
  if (!b.is_map()) b.fail("expected a map of bar settings");
  length_ = b.number("length", 1.0);
  if (!(length_ > 0)) b.fail_at("length", "expected a length > 0");
  EA_ = b.number("EA", 1.0);
  if (!(EA_ > 0)) b.fail_at("EA", "expected EA > 0");
  method_ = bar::parse_method(b.choice("method", bar_methods()));
  std::string system = b.choice("system", {"reduced", "full"}, "reduced");
  full_system_ = system == "full";
  if (full_system_ && method_ != bar::Method::edm && method_ != bar::Method::edm1 && method_ != bar::Method::edm2)
    b.fail_at("system", "system: full exists only for the EDM methods (edm, edm1, edm2)");
  if (b.has("n")) n_ = double(b.integer("n"));
  if (b.has("m")) m_ = double(b.integer("m"));
  if (b.has("horizon")) horizon_ = b.number("horizon");
  base_ = resolve(n_, m_, horizon_, b, b.has("n") ? "n" : "m");
  b.set_resolved("n", YAML::Node(base_.n));
  b.set_resolved("m", YAML::Node(base_.m));
  b.set_resolved("horizon", YAML::Node(base_.horizon));
  load_ = read_expression(b, "load", kLoadVars);

  auto read_end = [&](const std::string& key) {
    DeckNode e = b.child(key);
    if (!e.is_map()) e.fail("expected {type: dirichlet|neumann, value: ...}");
    std::string type = e.choice("type", {"dirichlet", "neumann"});
    return EndSpec{type == "dirichlet" ? EndType::dirichlet : EndType::neumann,
                   read_expression(e, "value", kBoundaryVars)};
  };
  left_ = read_end("left");
  right_ = read_end("right");
  if (left_->type == EndType::neumann && right_->type == EndType::neumann)
    b.fail_at("right", "Neumann at both ends is singular (the bar can move rigidly): make one end dirichlet");

  if (root.has("exact")) exact_ = read_expression(root, "exact", kExactVars);
  else (void)root.optional_child("exact");

  DeckNode err = root.section("error");
  error_.metric = err.choice("metric", {"relative", "absolute", "signed_relative"}, "relative");
  error_.from = read_expression(err, "from", kIndexVars, "1");
  error_.to = read_expression(err, "to", kIndexVars, "n");
  if (!exact_ && root.has("error") && err.size() > 3) err.fail("error settings need `exact`");

  if (auto st = root.optional_child("study")) {
    if (!st->is_map()) st->fail("expected {vary: horizon|m|n, values: [...]}");
    vary_ = st->choice("vary", {"horizon", "m", "n"});
    study_values_ = st->numbers("values");
    if (study_values_.empty()) st->fail_at("values", "expected at least one value");
    for (std::size_t k = 0; k < study_values_.size(); ++k) {
      double v = study_values_[k];
      std::string key = fmt::format("values[{}]", k);
      std::optional<double> n = n_, m = m_, h = horizon_;
      if (vary_ == "horizon") {
        h = v;
        if (m_) n.reset();
        else m.reset();
      } else if (vary_ == "m") {
        m = v;
        if (horizon_) n.reset();
        else h.reset();
      } else {
        n = v;
        if (m_) h.reset();
        else m.reset();
      }
      study_.push_back(resolve(n, m, h, *st, "values"));
      (void)key;
    }
  }

  DeckNode out = root.section("output");
  out_dir_ = out.string("dir", "out/bar");
  if (out_dir_.empty()) out.fail_at("dir", "expected a directory name");
}

std::string fmt_g(double v) { return fmt::format("{:.17g}", v); }

nlohmann::json BarProblem::run_one(const Resolution& r, const OutputDir& out, const std::string& csv_name) const {
  const double h = length_ / r.n;
  const double delta = r.m * h;
  BarSpec spec;
  spec.method = method_;
  spec.length = length_;
  spec.EA = EA_;
  spec.n = r.n;
  spec.m = r.m;
  spec.full_system = full_system_;
  auto end_value = [&](const EndSpec& e) {
    return End{e.type, e.value({h, delta, double(r.n), double(r.m), length_, length_, EA_})};
  };
  spec.left = end_value(*left_);
  spec.right = end_value(*right_);
  const Expression& load = *load_;
  spec.load = [&](int i, double x) {
    double dv = std::min({x, length_ - x, delta});  // eq. (37) at the node
    return load({x, h, delta, dv, double(i), double(r.n), double(r.m), length_, length_, EA_});
  };
  auto t0 = std::chrono::steady_clock::now();
  bar::BarSolution sol;
  try {
    sol = bar::solve_bar(spec);
  } catch (const std::exception& e) {
    throw RuntimeError(fmt::format("bar solve (n = {}, m = {}) failed: {}", r.n, r.m, e.what()));
  }
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  nlohmann::json j;
  j["method"] = bar::method_name(method_);
  j["n"] = r.n;
  j["m"] = r.m;
  j["h"] = h;
  j["horizon"] = delta;
  j["unknowns"] = sol.unknowns;
  j["solve_seconds"] = seconds;
  j["solution_file"] = csv_name;

  std::ostringstream csv;
  csv << (exact_ ? "i,x,u,u_exact,error\n" : "i,x,u\n");
  std::vector<double> ue(sol.u.size(), 0.0);
  for (std::size_t i = 0; i < sol.u.size(); ++i) {
    csv << i << ',' << fmt_g(sol.x[i]) << ',' << fmt_g(sol.u[i]);
    if (exact_) {
      ue[i] = (*exact_)({sol.x[i], h, delta, double(r.n), double(r.m), length_, length_, EA_});
      csv << ',' << fmt_g(ue[i]) << ',' << fmt_g(ue[i] - sol.u[i]);
    }
    csv << '\n';
  }
  out.write(csv_name, csv.str());

  if (exact_) {
    // The stated definitions (Section 6.1, 6.4): max over i = 1..n.
    double rel = 0, abs_err = 0;
    for (int i = 1; i <= r.n; ++i) {
      double e = ue[i] - sol.u[i];
      abs_err = std::max(abs_err, std::abs(e));
      if (ue[i] != 0.0) rel = std::max(rel, std::abs(e / ue[i]));
    }
    j["max_relative_error"] = rel;
    j["max_absolute_error"] = abs_err;
    // The deck's error convention (metric over nodes from..to).
    int from = int(std::lround(error_.from({double(r.n), double(r.m)})));
    int to = int(std::lround(error_.to({double(r.n), double(r.m)})));
    if (from < 0 || to > r.n || from > to)
      throw RuntimeError(fmt::format("error.from/error.to give nodes {}..{}, outside 0..{}", from, to, r.n));
    double val = 0;
    double signed_max = -std::numeric_limits<double>::infinity();
    for (int i = from; i <= to; ++i) {
      double e = ue[i] - sol.u[i];
      if (error_.metric == "absolute") val = std::max(val, std::abs(e));
      else if (ue[i] != 0.0) {
        if (error_.metric == "relative") val = std::max(val, std::abs(e / ue[i]));
        else signed_max = std::max(signed_max, (sol.u[i] - ue[i]) / ue[i]);
      }
    }
    if (error_.metric == "signed_relative") val = std::isfinite(signed_max) ? std::abs(signed_max) : 0.0;
    j["error"] = val;
    j["error_metric"] = error_.metric;
    j["error_nodes"] = {from, to};
  }
  return j;
}

nlohmann::json BarProblem::run(const OutputDir& out, const RunOptions& options) {
  nlohmann::json summary;
  summary["problem"] = "bar";
  summary["status"] = "completed";
  if (study_.empty()) {
    nlohmann::json j = run_one(base_, out, "solution.csv");
    summary.update(j);
    return summary;
  }
  summary["method"] = bar::method_name(method_);
  summary["study"] = {{"vary", vary_}, {"values", study_values_}};
  nlohmann::json runs = nlohmann::json::array();
  std::ostringstream csv;
  csv << "run,value,n,m,h,horizon,max_relative_error,max_absolute_error,error,rate_max_relative_error,rate_error,solution_file\n";
  for (std::size_t k = 0; k < study_.size(); ++k) {
    std::string name = fmt::format("solution-{:02d}.csv", k);
    nlohmann::json j = run_one(study_[k], out, name);
    j["value"] = study_values_[k];
    // Observed rate between consecutive runs in h: log(e_{k-1}/e_k) / log(h_{k-1}/h_k).
    for (const char* key : {"max_relative_error", "error"}) {
      std::string rk = std::string("rate_") + key;
      j[rk] = nullptr;
      if (k > 0 && j.contains(key)) {
        const auto& prev = runs[k - 1];
        double e0 = prev[key], e1 = j[key], h0 = prev["h"], h1 = j["h"];
        if (e0 > 0 && e1 > 0 && h0 != h1) j[rk] = std::log(e0 / e1) / std::log(h0 / h1);
      }
    }
    auto num = [&](const char* key) {
      return j.contains(key) && !j[key].is_null() ? fmt_g(j[key].get<double>()) : std::string();
    };
    csv << k << ',' << fmt_g(study_values_[k]) << ',' << study_[k].n << ',' << study_[k].m << ',' << num("h") << ','
        << num("horizon") << ',' << num("max_relative_error") << ',' << num("max_absolute_error") << ','
        << num("error") << ',' << num("rate_max_relative_error") << ',' << num("rate_error") << ',' << name << '\n';
    runs.push_back(j);
    out.write("study.csv", csv.str());  // rewritten after each run: an interruption keeps what was done
    if (!options.quiet) std::fprintf(stderr, "horizon: run %zu/%zu (n = %d, m = %d) done\n", k + 1, study_.size(),
                                     study_[k].n, study_[k].m);
  }
  summary["runs"] = runs;
  nlohmann::json rates = nlohmann::json::array();
  for (std::size_t k = 1; k < runs.size(); ++k) rates.push_back(runs[k]["rate_max_relative_error"]);
  summary["rates"] = rates;
  return summary;
}

}  // namespace

std::vector<std::string> bar_methods() { return {"llem", "edm", "edm1", "edm2", "vhm"}; }

std::unique_ptr<Problem> make_bar_problem(const DeckNode& root) { return std::make_unique<BarProblem>(root); }

}  // namespace horizon
