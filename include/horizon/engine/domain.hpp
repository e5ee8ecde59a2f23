// The bounded domain Omega (a box minus shapes), the constrained layer Gamma and the gap Lambda on the periodic box (Section 4.2).
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "horizon/core/grid.hpp"

namespace horizon {
class DeckNode;
}

namespace horizon::engine {

/// A shape subtracted from the Omega box. Coordinates in length units; unused axes ignored.
struct Shape {
  enum class Type { box, sphere, cylinder };
  Type type = Type::box;
  std::array<double, 3> lo{0, 0, 0}, hi{0, 0, 0};  ///< box
  std::array<double, 3> center{0, 0, 0};          ///< sphere, cylinder
  double radius = 0;                              ///< sphere, cylinder
  double half_length = 0;                         ///< cylinder: |(x - center) . axis| < half_length
  int axis = 2;                                   ///< cylinder axis (0 x, 1 y, 2 z)
  /// Open interior: a point on the shape's surface stays in Omega.
  bool contains(const std::array<double, 3>& p, int dim) const;
};

enum class NodeKind : std::uint8_t { omega = 0, gamma = 1, gap = 2 };

/// Omega = [omega_lo, omega_hi] (closed) minus the shapes; Gamma = nodes outside Omega within delta of a node
/// of Omega (`gamma_complement`: every node outside Omega); Lambda = the rest (eqs. 38, 41).
struct DomainSpec {
  std::array<double, 3> omega_lo{0, 0, 0}, omega_hi{0, 0, 0};
  std::vector<Shape> cutouts;
  bool gamma_complement = false;
};

struct Domain {
  std::vector<NodeKind> kind;          ///< per padded index (padding: gap)
  std::vector<std::int64_t> omega;     ///< padded indices of Omega nodes, in storage order
  std::vector<std::int64_t> gamma;     ///< padded indices of Gamma nodes
  std::vector<std::int64_t> gap;       ///< padded indices of Lambda nodes
};

/// The mask chi of eq. 41 as a padded array (1 on Omega, else 0), for the engines that need it as numbers;
/// the domain itself keeps only the 1-byte kinds.
std::vector<double> omega_mask(const Domain& d);
/// Node coordinates (unused axes 0).
std::array<double, 3> node_point(const Grid& g, std::int64_t i, std::int64_t j, std::int64_t l);
/// Is point p in Omega (closed box, open cutouts)? Tolerance 1e-9 of the spacing on the box faces.
bool in_omega(const Grid& g, const DomainSpec& s, const std::array<double, 3>& p);
/// Does some node of g lie in Omega (in_omega)? Stops at the first one (a full pass only when there is none).
bool omega_holds_a_node(const Grid& g, const DomainSpec& s);
/// The deck check of it, shared by the physics readers: when no node lies in Omega, throws InputError at
/// domain.cutouts if there are cutouts ("the cutouts cover every node of Omega"), else at domain.omega ("the Omega box
/// holds no node of the grid (REMEDY)"). `root`: the deck's top level.
void require_omega_nodes(const DeckNode& root, const Grid& g, const DomainSpec& s, const std::string& remedy);

/// Classifies every node. Gamma by the layer rule is found with an FFT convolution of the Omega mask with
/// the ball |xi| <= delta (O(N log N)).
Domain build_domain(const Grid& g, const DomainSpec& s, double delta, int threads);

/// The classification from node kinds with Omega already marked (padded layout, every other node gap): Gamma by the
/// FFT dilation within delta (or every node outside Omega with gamma_complement), then the node lists. build_domain
/// and geometry::classify share it.
Domain complete_domain(const Grid& g, std::vector<NodeKind> kind, double delta, bool gamma_complement, int threads);

}  // namespace horizon::engine
