// Internal to src/diffusion: the input checks of the diffusion reader (geometry, expressions, stability, memory).
#pragma once
#include <array>
#include <cstddef>
#include <string>

#include "horizon/core/deck.hpp"
#include "horizon/diffusion/spec.hpp"

namespace horizon::diffusion {

/// A cutout must lie inside the Omega box (not leave it; cross a face only where the face is a symmetry plane: zero-flux
/// Neumann, on or midway between node layers, the cutout symmetric about it). Needs s.boundary.outer read.
void check_cutout_geometry(const DeckNode& c, int dim, std::size_t index, const Shape& sh, const DiffusionSpec& s);
/// Is the face on a node layer or midway between two, so that the nearest mirror maps nodes onto nodes exactly?
bool symmetry_plane_on_nodes(const Grid& g, const Face& f);
/// The kernel constant c of kernel.normalize (continuum: from the continuum second moment; discrete: from the grid's).
double normalization_constant(KernelType type, const std::string& normalize, const Grid& g, double delta, const DeckNode& k);
/// The spectral-radius bound of the semi-discrete operator; an input error (at diffusivity or nonlinear.f) when it is
/// not a finite positive number.
double stability_rate(const DeckNode& root, const DiffusionSpec& s);
/// A probe's nearest node must be an Omega node (else it would record a fictitious value).
void check_probe(const DeckNode& p, std::size_t index, const std::array<double, 3>& x, const DiffusionSpec& s);
/// Every expression evaluated where the run will evaluate it (initial and source on Omega, at t = 0 and t_final, exact,
/// boundary values on their faces, volume data off Omega, f and h with u0): NaN or inf is an input error at its key.
void check_expressions(const DeckNode& root, const DiffusionSpec& s);
/// Omega holds nodes (a cutout may cover it all).
void check_domain_not_empty(const DeckNode& root, const DiffusionSpec& s);
/// The fictitious-node mirrors of local conditions stay inside the Omega box.
void check_domain(const DeckNode& root, const DiffusionSpec& s);
/// What in the box deck's conditions depends on t ("a boundary face value", "a cutout face value", "a cutout volume
/// value", "boundary.volume"), or "" when nothing does; with `geometry`, also its boundary.volume and region values.
std::string boundary_time_dependence(const DiffusionSpec& s, bool with_geometry);
/// The memory estimate of the run, refused (InputError at discretization.cells) when it exceeds the available memory.
preflight::MemoryEstimate preflight_memory(const DeckNode& root, const DiffusionSpec& s);

}  // namespace horizon::diffusion
