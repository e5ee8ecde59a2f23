// The problem registry: maps `problem:` in a deck to its reader.
#include "horizon/core/problem.hpp"

#include <fmt/format.h>

#include "horizon/bar/bar_problem.hpp"
#include "horizon/diffusion/backend.hpp"
#include "horizon/diffusion/diffusion_problem.hpp"

namespace horizon {

const std::vector<ProblemInfo>& problem_registry() {
  static const std::vector<ProblemInfo> registry = {
      {"bar", "1D static peridynamic bar with local boundary conditions (Prudhomme & Diehl 2020)",
       make_bar_problem},
      {"diffusion", "FCBM peridynamic transient diffusion in 1D/2D/3D (Jafarzadeh et al. 2021)", make_diffusion_problem},
  };
  return registry;
}

std::unique_ptr<Problem> make_problem(const Deck& deck) {
  DeckNode root = deck.root();
  std::vector<std::string> names;
  for (const auto& p : problem_registry()) names.push_back(p.name);
  std::string name = root.choice("problem", names);
  std::unique_ptr<Problem> problem;
  for (const auto& p : problem_registry())
    if (p.name == name) problem = p.make(root);
  deck.check_unused();
  return problem;
}

std::vector<std::pair<std::string, std::vector<std::string>>> capabilities() {
  std::vector<std::pair<std::string, std::vector<std::string>>> caps;
  std::vector<std::string> problems;
  for (const auto& p : problem_registry()) problems.push_back(p.name);
  caps.emplace_back("problems", problems);
  caps.emplace_back("bar methods", bar_methods());
  caps.emplace_back("diffusion kernels", diffusion_kernels());
  caps.emplace_back("diffusion operators", diffusion_operators());
  caps.emplace_back("diffusion integrators", diffusion_integrators());
  caps.emplace_back("backends", compiled_backends());
  return caps;
}

}  // namespace horizon
