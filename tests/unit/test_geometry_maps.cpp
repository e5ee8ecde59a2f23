// The geometry path on today's boxes: classify() equals build_domain and the new maps equal Constraints bit for bit.
#include <algorithm>
#include <gtest/gtest.h>

#include <memory>

#include "horizon/core/errors.hpp"
#include "horizon/engine/constraints.hpp"
#include "horizon/engine/domain.hpp"
#include "horizon/geometry/classify.hpp"
#include "horizon/geometry/csg.hpp"
#include "horizon/geometry/fictitious.hpp"
#include "horizon/geometry/primitives.hpp"

namespace horizon::diffusion {}
namespace {

using namespace horizon::diffusion;
using namespace horizon::engine;
using horizon::Grid;
using horizon::Expression;
namespace geo = horizon::geometry;

Grid grid(int dim, std::int64_t cells, double lo, double len) {
  Grid g;
  g.dim = dim;
  for (int a = 0; a < dim; ++a) {
    g.cells[a] = cells;
    g.lo[a] = lo;
    g.spacing[a] = len / double(cells);
  }
  return g;
}

Face face(const std::string& name, int axis, double pos, int sign, BcType t, const std::string& v) {
  Face f;
  f.name = name;
  f.axis = axis;
  f.position = pos;
  f.sign = sign;
  f.type = t;
  f.value = Expression(v, node_variables());
  return f;
}

geo::BoundaryRegion region(const std::string& on, BcType t, const std::string& v) {
  geo::BoundaryRegion r;
  r.label = on;
  r.on = on;
  r.type = t;
  r.value = Expression(v, geo::boundary_variables());
  return r;
}

const char* kNames[6] = {"x-", "x+", "y-", "y+", "z-", "z+"};

struct Case {
  Grid g;
  DomainSpec ds;
  BoundarySpec bs;
  std::unique_ptr<geo::Shape> shape;
  std::vector<geo::BoundaryRegion> regions;
  double delta;
};

// Omega = [-0.5, 0.5]^dim with mixed conditions on its faces, optionally minus a box cutout named "hole".
Case box_case(int dim, std::int64_t cells, double delta, bool cutout, bool time_dep, Mirror mirror) {
  Case c;
  c.delta = delta;
  c.g = grid(dim, cells, -0.5 - delta, 1.0 + 2 * delta);
  geo::Vec3 lo{0, 0, 0}, hi{0, 0, 0};
  for (int a = 0; a < dim; ++a) {
    c.ds.omega_lo[a] = lo[a] = -0.5;
    c.ds.omega_hi[a] = hi[a] = 0.5;
  }
  const std::vector<std::string> values{"1 + x*x - y", time_dep ? "sin(t) + x*y" : "2*y + 0.5", "-x + 3*z",
                                        "x*y*z", "0.25", "y - z"};
  c.bs.mirror = mirror;
  for (int f = 0; f < 2 * dim; ++f) {
    BcType t = f % 3 == 1 ? BcType::neumann : BcType::dirichlet;
    int a = f / 2;
    bool up = f % 2;
    c.bs.outer.push_back(face(kNames[f], a, up ? hi[a] : lo[a], up ? 1 : -1, t, values[std::size_t(f)]));
    c.regions.push_back(region(kNames[f], t, values[std::size_t(f)]));
  }
  auto outer = std::make_unique<geo::Box>(dim, lo, hi);
  if (!cutout) {
    c.shape = std::move(outer);
    return c;
  }
  Shape s;
  s.type = Shape::Type::box;
  s.lo = {-0.213, -0.157, -0.119};  // off the node lines (a node on a cutout face rounds either way)
  s.hi = {0.109, 0.241, 0.187};
  c.ds.cutouts.push_back(s);
  std::vector<Face> cf;
  for (int f = 0; f < 2 * dim; ++f) {
    BcType t = f % 2 ? BcType::neumann : BcType::dirichlet;
    int a = f / 2;
    bool up = f % 2;
    std::string v = f % 2 ? "0.3*x" : "1 - y";
    cf.push_back(face(kNames[f], a, up ? s.hi[a] : s.lo[a], up ? -1 : 1, t, v));
    c.regions.push_back(region(std::string("hole.") + kNames[f], t, v));
  }
  c.bs.cutout_faces.push_back(std::move(cf));
  std::vector<std::unique_ptr<geo::Shape>> ch;
  ch.push_back(std::move(outer));
  ch.push_back(std::make_unique<geo::Box>(dim, geo::Vec3{s.lo[0], s.lo[1], s.lo[2]}, geo::Vec3{s.hi[0], s.hi[1], s.hi[2]}, "hole"));
  c.shape = std::make_unique<geo::Csg>(dim, geo::CsgOp::subtract, std::move(ch));
  return c;
}

void expect_same(const Case& c, bool average_ties = false, bool exact = true) {
  Domain old_d = build_domain(c.g, c.ds, c.delta, 1);
  geo::ClassifyOptions co;
  co.allow_shared_wrap = true;  // today's default box: Omega grown by exactly delta
  Domain new_d = geo::classify(c.g, *c.shape, c.delta, 1, co);
  ASSERT_EQ(old_d.kind, new_d.kind);
  ASSERT_EQ(old_d.gamma, new_d.gamma);
  ASSERT_EQ(old_d.omega, new_d.omega);
  Constraints old_c(c.g, c.ds, old_d, c.bs, c.delta, 1.0, 1);
  geo::MirrorOptions mo;
  mo.mirror = c.bs.mirror;
  mo.average_ties = average_ties;
  geo::MapStats st;
  Constraints new_c = geo::make_constraints(c.g, new_d, *c.shape, c.regions, c.delta, 1.0, mo, 1, &st);
  auto sorted = [](std::vector<std::int64_t> v) {
    std::sort(v.begin(), v.end());
    return v;
  };
  EXPECT_EQ(sorted(old_c.gamma_nodes()), sorted(new_c.gamma_nodes()));
  if (exact) {
    EXPECT_EQ(old_c.gamma_nodes(), new_c.gamma_nodes());  // same maps: the same stored order
  }
  EXPECT_EQ(old_c.depends_on_time(), new_c.depends_on_time());
  EXPECT_EQ(st.bytes, new_c.bytes());  // the builder's statistics: what the Constraints hold
  for (double t : {0.0, 0.37}) {
    old_c.set_time(t);
    new_c.set_time(t);
    if (exact) {
      const auto fo = old_c.flat_maps(), fn = new_c.flat_maps();
      EXPECT_EQ(fo.ptr, fn.ptr);
      EXPECT_EQ(fo.idx, fn.idx);
      EXPECT_EQ(fo.w, fn.w);
      EXPECT_EQ(old_c.offsets(), new_c.offsets());
    }
  }
  std::printf("gamma %zu terms %zu data %zu bytes/gamma %.1f ties %zu seq %zu\n", st.gamma, st.terms, st.data_terms,
              st.bytes_per_gamma(), st.tied_nodes, st.sequential);
}

}  // namespace

TEST(GeometryMaps, Box2dMatchesConstraintsBitForBit) {
  for (Mirror m : {Mirror::interpolate, Mirror::nearest}) {
    expect_same(box_case(2, 48, 0.1, false, false, m));
    expect_same(box_case(2, 42, 0.13, false, true, m));  // m = delta/h not an integer, time-dependent data
  }
}

TEST(GeometryMaps, Box3dMatchesConstraintsBitForBit) {
  for (Mirror m : {Mirror::interpolate, Mirror::nearest}) expect_same(box_case(3, 21, 0.2, false, true, m));
}

TEST(GeometryMaps, BoxCutoutMatchesConstraintsBitForBit) {
  // Today's cutout rule takes the first nearest face; average_ties = false reproduces it.
  for (Mirror m : {Mirror::interpolate, Mirror::nearest}) {
    expect_same(box_case(2, 60, 0.1, true, false, m));
    expect_same(box_case(3, 28, 0.2, true, true, m));
  }
}

TEST(GeometryMaps, ClassifyMatchesBuildDomainWithCurvedCutouts) {
  Case c = box_case(3, 30, 0.2, false, false, Mirror::interpolate);
  Shape sph;
  sph.type = Shape::Type::sphere;
  sph.center = {0.1, -0.05, 0.0};
  sph.radius = 0.2;
  Shape cyl;
  cyl.type = Shape::Type::cylinder;
  cyl.center = {-0.2, 0.2, 0.1};
  cyl.radius = 0.15;
  cyl.half_length = 0.2;
  cyl.axis = 1;
  c.ds.cutouts = {sph, cyl};
  std::vector<std::unique_ptr<geo::Shape>> ch;
  ch.push_back(std::move(c.shape));
  ch.push_back(std::make_unique<geo::Sphere>(3, geo::Vec3{0.1, -0.05, 0.0}, 0.2));
  ch.push_back(std::make_unique<geo::Cylinder>(geo::Vec3{-0.2, 0.2, 0.1}, 0.15, 0.2, 1));
  geo::Csg shape(3, geo::CsgOp::subtract, std::move(ch));
  geo::ClassifyOptions co;
  co.allow_shared_wrap = true;
  Domain a = build_domain(c.g, c.ds, c.delta, 1), b = geo::classify(c.g, shape, c.delta, 1, co);
  EXPECT_EQ(a.kind, b.kind);
}

TEST(GeometryMaps, ConstraintsFromMapsChecksItsInput) {
  Case c = box_case(2, 48, 0.1, false, false, Mirror::interpolate);
  geo::ClassifyOptions co;
  co.allow_shared_wrap = true;
  Domain d = geo::classify(c.g, *c.shape, c.delta, 1, co);
  auto maps = geo::build_constraint_maps(c.g, d, *c.shape, c.regions, c.delta, 1.0, {}, 1);
  auto bad = maps;
  bad.idx[0] = d.gap.front();
  EXPECT_THROW(Constraints(c.g, d, bad, c.delta, 1.0, 1), std::invalid_argument);
  bad = maps;
  bad.ptr.pop_back();
  EXPECT_THROW(Constraints(c.g, d, bad, c.delta, 1.0, 1), std::invalid_argument);
  bad = maps;
  bad.gamma.pop_back();
  EXPECT_THROW(Constraints(c.g, d, bad, c.delta, 1.0, 1), std::invalid_argument);
  Constraints ok(c.g, d, maps, c.delta, 1.0, 1);
  EXPECT_EQ(ok.gamma_size(), d.gamma.size());
  EXPECT_FALSE(ok.depends_on_time());
}
