// Shapes of horizon::geometry: distances, closest points, normals, CSG, level sets, rasters, STL, and their input errors.
#include "support/scratch.hpp"
#include <gtest/gtest.h>
#include <hdf5.h>
#include <png.h>

#include <filesystem>
#include <fstream>
#include <numbers>

#include "horizon/core/errors.hpp"
#include "horizon/engine/constraints.hpp"
#include "horizon/geometry/classify.hpp"
#include "horizon/geometry/csg.hpp"
#include "horizon/geometry/fictitious.hpp"
#include "horizon/geometry/level_set.hpp"
#include "horizon/geometry/primitives.hpp"
#include "horizon/geometry/raster.hpp"
#include "horizon/geometry/raster_shape.hpp"
#include "horizon/geometry/stl.hpp"

namespace horizon::diffusion {}
namespace {

using namespace horizon::diffusion;
using namespace horizon::engine;
using horizon::Grid;
namespace geo = horizon::geometry;
using geo::Vec3;
using geo::operator-;
using geo::operator+;
using geo::operator*;
using horizon::Expression;

std::string scratch(const std::string& name) {
  std::filesystem::create_directories(horizon::testing::hz("geometry"));
  return horizon::testing::hz("geometry") + "/" + name;
}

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

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const horizon::InputError& e) {
    return e.what();
  } catch (const std::invalid_argument& e) {
    return std::string("invalid_argument: ") + e.what();
  }
  return "";
}

// Checks phi, the closest point (on the boundary: phi(x_b) ~ 0, |x - x_b| = |phi|) and the normal direction.
void check_projection(const geo::Shape& s, const Vec3& x, double tol) {
  auto p = s.project(x);
  EXPECT_NEAR(std::abs(s.phi(p.point)), 0.0, tol) << s.name() << " at " << x[0] << "," << x[1] << "," << x[2];
  EXPECT_NEAR(geo::norm(x - p.point), std::abs(p.distance), tol);
  EXPECT_NEAR(p.distance, s.phi(x), tol);
  EXPECT_NEAR(geo::norm(p.normal), 1.0, 1e-12);
}

}  // namespace

TEST(GeometryShapes, PrimitiveDistancesAndClosestPoints) {
  geo::Sphere disk(2, {0.1, -0.2, 0}, 0.5, "disk");
  EXPECT_NEAR(disk.phi({0.1, 0.5, 0}), 0.2, 1e-15);
  EXPECT_NEAR(disk.phi({0.1, -0.2, 0}), -0.5, 1e-15);
  auto p = disk.project({0.8, -0.2, 0});
  EXPECT_NEAR(p.point[0], 0.6, 1e-15);
  EXPECT_NEAR(p.normal[0], 1.0, 1e-15);
  geo::Ellipsoid ell(2, {0, 0, 0}, {0.6, 0.3, 0});
  // Brute force: the distance to 200000 points of the ellipse.
  for (Vec3 x : {Vec3{0.9, 0.4, 0}, Vec3{0.1, 0.05, 0}, Vec3{0.0, 0.29, 0}, Vec3{-0.5, -0.5, 0}}) {
    double best = 1e300;
    for (int k = 0; k < 200000; ++k) {
      double t = 2 * std::numbers::pi * k / 200000;
      best = std::min(best, std::hypot(x[0] - 0.6 * std::cos(t), x[1] - 0.3 * std::sin(t)));
    }
    EXPECT_NEAR(std::abs(ell.phi(x)), best, 1e-6);
    check_projection(ell, x, 1e-12);
  }
  geo::Ellipsoid ell3(3, {0, 0, 0}, {0.6, 0.4, 0.3});
  for (Vec3 x : {Vec3{0.9, 0.4, 0.2}, Vec3{0.1, 0.05, 0.02}, Vec3{0, 0, 0.1}}) check_projection(ell3, x, 1e-12);
  geo::Box rot(2, {0, 0, 0}, {0.5, 0.25, 0}, geo::rotation_2d(30), "sq");
  const double c = std::cos(std::numbers::pi / 6), s = std::sin(std::numbers::pi / 6);
  // A point 0.1 beyond the local x+ face along its normal.
  Vec3 x{0.6 * c, 0.6 * s, 0};
  EXPECT_NEAR(rot.phi(x), 0.1, 1e-14);
  auto pr = rot.project(x);
  EXPECT_NEAR(pr.normal[0], c, 1e-14);
  EXPECT_NEAR(pr.normal[1], s, 1e-14);
  EXPECT_EQ(geo::piece_name(pr.owner, pr.face), "sq.x+");
  for (Vec3 q : {Vec3{0.7, 0.7, 0}, Vec3{0.1, 0.05, 0}, Vec3{-0.6, 0.1, 0}}) check_projection(rot, q, 1e-12);
  geo::Box rot3(3, {0, 0, 0}, {0.5, 0.3, 0.2}, geo::rotation_axis_angle({1, 1, 0}, 40));
  for (Vec3 q : {Vec3{0.7, 0.7, 0.3}, Vec3{0.1, 0.05, 0.01}}) check_projection(rot3, q, 1e-12);
  geo::Cylinder cyl({0, 0, 0}, 0.3, 0.5, 1, "pipe");
  EXPECT_NEAR(cyl.phi({0.5, 0, 0}), 0.2, 1e-15);
  EXPECT_NEAR(cyl.phi({0, 0.7, 0}), 0.2, 1e-15);
  EXPECT_NEAR(cyl.phi({0.4, 0.6, 0}), std::hypot(0.1, 0.1), 1e-15);
  for (Vec3 q : {Vec3{0.5, 0.1, 0.2}, Vec3{0.05, 0.45, 0.0}, Vec3{0.4, 0.6, 0.1}}) check_projection(cyl, q, 1e-12);
  geo::HalfSpace hs(3, {0, 0, 0.2}, {0, 0, 2});
  EXPECT_NEAR(hs.phi({1, 2, 0.5}), 0.3, 1e-15);
  geo::Polygon tri({{0, 0}, {1, 0}, {0, 1}}, "tri");
  EXPECT_NEAR(tri.phi({0.25, 0.25, 0}), -0.25, 1e-15);
  EXPECT_NEAR(tri.phi({1, 1, 0}), std::sqrt(0.5), 1e-15);
  for (Vec3 q : {Vec3{1, 1, 0}, Vec3{-0.2, -0.3, 0}, Vec3{0.2, 0.3, 0}}) check_projection(tri, q, 1e-12);
  EXPECT_EQ(geo::piece_name(tri.project({0.5, -0.1, 0}).owner, tri.project({0.5, -0.1, 0}).face), "tri.e0");
}

TEST(GeometryShapes, CsgAndLevelSet) {
  std::vector<std::unique_ptr<geo::Shape>> ch;
  ch.push_back(std::make_unique<geo::Sphere>(2, Vec3{0, 0, 0}, 0.5, "outer"));
  ch.push_back(std::make_unique<geo::Sphere>(2, Vec3{0, 0, 0}, 0.2, "hole"));
  geo::Csg ring(2, geo::CsgOp::subtract, std::move(ch));
  EXPECT_NEAR(ring.phi({0.35, 0, 0}), -0.15, 1e-15);
  EXPECT_NEAR(ring.phi({0.1, 0, 0}), 0.1, 1e-15);
  EXPECT_TRUE(ring.contains({0.2, 0, 0}, 0));    // the hole's boundary belongs to Omega
  EXPECT_FALSE(ring.contains({0.19, 0, 0}, 0));
  auto p = ring.project({0.1, 0, 0});
  EXPECT_EQ(geo::piece_name(p.owner, p.face), "hole");
  EXPECT_NEAR(p.normal[0], -1.0, 1e-15);  // Omega's outward normal points into the hole
  // Level set of the same annulus: closest points and distances to Newton accuracy.
  geo::LevelSet ls(2, Expression("(x^2 + y^2 - 0.25) * (x^2 + y^2 - 0.04)", {"x", "y", "z"}), {-1, -1, 0}, {1, 1, 0}, "ls");
  geo::LevelSet disk(2, Expression("x^2 + y^2 - 0.25", {"x", "y", "z"}), {-1, -1, 0}, {1, 1, 0});
  geo::Sphere exact(2, {0, 0, 0}, 0.5);
  for (Vec3 x : {Vec3{0.6, 0.1, 0}, Vec3{0.31, -0.2, 0}, Vec3{-0.05, 0.45, 0}}) {
    EXPECT_NEAR(disk.phi(x), exact.phi(x), 1e-9);
    auto a = disk.project(x), b = exact.project(x);
    EXPECT_NEAR(geo::norm(a.point - b.point), 0.0, 1e-9);
    EXPECT_NEAR(geo::dot(a.normal, b.normal), 1.0, 1e-12);
  }
  {  // more threads than cores (parser copies): the same mask
    Grid g = grid(2, 64, -1.2, 2.4);
    EXPECT_EQ(geo::classify(g, disk, 0.1, 1).kind, geo::classify(g, disk, 0.1, 7).kind);
  }
  EXPECT_NEAR(ls.phi({0.1, 0, 0}), 0.1, 1e-9);
  EXPECT_NEAR(ls.phi({0.35, 0, 0}), -0.15, 1e-9);
  // A CSG union with a tie: the midpoint between two disks is equidistant, reflect() averages the two pieces.
  std::vector<std::unique_ptr<geo::Shape>> u;
  u.push_back(std::make_unique<geo::Sphere>(2, Vec3{-0.4, 0, 0}, 0.3, "a"));
  u.push_back(std::make_unique<geo::Sphere>(2, Vec3{0.4, 0, 0}, 0.3, "b"));
  geo::Csg two(2, geo::CsgOp::unite, std::move(u));
  std::vector<geo::Reflection> refl;
  two.reflect({0, 0.05, 0}, false, geo::Tolerances{1e-9, 1e-9, true}, 1.0, refl);
  ASSERT_EQ(refl.size(), 2u);
  EXPECT_DOUBLE_EQ(refl[0].weight, 0.5);
  EXPECT_EQ(refl[0].owner->name(), "a");
  EXPECT_EQ(refl[1].owner->name(), "b");
}

TEST(GeometryShapes, BadGeometryIsAnInputError) {
  Grid g = grid(2, 40, -1, 2);
  geo::Sphere far(2, {5, 5, 0}, 0.3);
  EXPECT_NE(error_of([&] { geo::classify(g, far, 0.1, 1); }).find("holds no grid node"), std::string::npos);
  geo::Sphere big(2, {0, 0, 0}, 0.95);
  EXPECT_NE(error_of([&] { geo::classify(g, big, 0.1, 1); }).find("no room for the Gamma layer"), std::string::npos);
  geo::Box exact(2, {-0.9, -0.9, 0}, {0.9, 0.9, 0});
  EXPECT_NE(error_of([&] { geo::classify(g, exact, 0.1, 1); }).find("grown by exactly the horizon"), std::string::npos);
  geo::Sphere ball(3, {0, 0, 0}, 0.5);
  EXPECT_NE(error_of([&] { geo::classify(g, ball, 0.1, 1); }).find("a 3D shape on a 2D grid"), std::string::npos);
  EXPECT_NE(error_of([&] { geo::Polygon({{0, 0}, {2, 2}, {2, 0}, {0, 1}}); }).find("cross"), std::string::npos);
  EXPECT_NE(error_of([&] { geo::Polygon({{0, 0}, {1, 1}}); }).find("at least 3"), std::string::npos);
  EXPECT_NE(error_of([&] { geo::checked_rotation({Vec3{1, 0, 0}, Vec3{0, 2, 0}, Vec3{0, 0, 1}}); }).find("orthonormal"),
            std::string::npos);
  // Region errors: a where that selects nothing, and Gamma nodes no region covers.
  geo::Sphere disk(2, {0, 0, 0}, 0.5, "disk");
  Domain d = geo::classify(g, disk, 0.1, 1);
  auto reg = [](const std::string& on, const std::string& where) {
    geo::BoundaryRegion r;
    r.label = "boundary.regions[0]";
    r.on = on;
    if (!where.empty()) r.where.emplace(where, geo::where_variables());
    return r;
  };
  std::vector<geo::BoundaryRegion> rs{reg("", "x > 0"), reg("", "x > 5")};
  rs[1].label = "boundary.regions[1]";
  std::string e = error_of([&] { geo::build_constraint_maps(g, d, disk, {rs[0]}, 0.1, 1, {}, 1); });
  EXPECT_NE(e.find("no boundary region covers"), std::string::npos) << e;
  EXPECT_NE(e.find("x in [-0.5"), std::string::npos) << e;
  geo::BoundaryRegion all = reg("", "");
  e = error_of([&] { geo::build_constraint_maps(g, d, disk, {all, rs[1]}, 0.1, 1, {}, 1); });
  EXPECT_NE(e.find("boundary.regions[1]: covers no Gamma node"), std::string::npos) << e;
  e = error_of([&] { geo::build_constraint_maps(g, d, disk, {reg("nothere", "")}, 0.1, 1, {}, 1); });
  EXPECT_NE(e.find("on: 'nothere' names no primitive or face of the domain (names: disk)"), std::string::npos) << e;
  geo::BoundaryRegion nt = reg("", "");
  nt.value = Expression("nx*t", geo::boundary_variables());
  e = error_of([&] { geo::build_constraint_maps(g, d, disk, {nt}, 0.1, 1, {}, 1); });
  EXPECT_NE(e.find("uses the normal (nx, ny, nz) and t"), std::string::npos) << e;
}

// Linear fields are reproduced exactly by the maps on curved, rotated and CSG boundaries (Dirichlet and Neumann).
TEST(GeometryShapes, LinearFieldsAreExactOnCurvedBoundaries) {
  const std::string u = "0.3 + 0.7*x - 0.4*y + 0.2*z";
  const std::string q = "0.7*nx - 0.4*ny + 0.2*nz";
  // Exact fractions: the maps reproduce the linear field to round-off. Fractions in 2^-32 steps (the default, so
  // that the maps compact): each mirror point moves by at most 2^-33 h_a per axis, an error of at most
  // A 2^-33 sum_a h_a |du/dx_a| with A = 1 for a plain mirror; A < 16 bounds the third-order Neumann rule near the
  // boundary (|c1| + |c2| = 1 + 2 |f| with |f| <= (L1 - d) / h <= 4 sqrt(3), fictitious.cpp).
  auto check = [&](const Grid& g, const geo::Shape& s, double delta, std::vector<geo::BoundaryRegion> regs) {
    Domain d = geo::classify(g, s, delta, 1);
    double grad_h = 0;
    const double grad[3] = {0.7, 0.4, 0.2};
    for (int a = 0; a < g.dim; ++a) grad_h += g.spacing[std::size_t(a)] * grad[a];
    for (bool quantize : {false, true}) {
      geo::MirrorOptions mo;
      mo.quantize = quantize;
      Constraints c = geo::make_constraints(g, d, s, regs, delta, 1.0, mo, 1);
      std::vector<double> f(std::size_t(g.padded_size()), 0.0), ex(f.size(), 0.0);
      NodeFunction(Expression(u, node_variables()), g, delta, 1, 1).evaluate(nullptr, 0, ex.data());
      for (auto n : d.omega) f[std::size_t(n)] = ex[std::size_t(n)];
      c.set_time(0);
      c.apply(f.data());
      double e = 0;
      for (auto n : d.gamma) e = std::max(e, std::abs(f[std::size_t(n)] - ex[std::size_t(n)]));
      const double bound = quantize ? 16.0 * std::ldexp(grad_h, -33) + 1e-13 : 1e-12;
      EXPECT_LT(e, bound) << s.name() << (quantize ? " (2^-32 fractions)" : " (exact fractions)");
      if (quantize) std::printf("%s: max error %.3g = %.2f x 2^-33 sum h |grad u|\n", s.name().c_str(), e, e / std::ldexp(grad_h, -33));
    }
  };
  auto dir = [&](const std::string& on) {
    geo::BoundaryRegion r;
    r.label = "dirichlet";
    r.on = on;
    r.value = Expression(u, geo::boundary_variables());
    return r;
  };
  auto neu = [&](const std::string& on, const std::string& where = "") {
    geo::BoundaryRegion r;
    r.label = "neumann";
    r.on = on;
    if (!where.empty()) r.where.emplace(where, geo::where_variables());
    r.type = BcType::neumann;
    r.value = Expression(q, geo::boundary_variables());
    return r;
  };
  Grid g2 = grid(2, 64, -0.8, 1.6);
  check(g2, geo::Sphere(2, {0, 0, 0}, 0.5, "disk"), 0.1, {neu("", "y > 0"), dir("")});
  check(g2, geo::Box(2, {0.01, 0, 0}, {0.45, 0.4, 0}, geo::rotation_2d(30), "sq"), 0.1, {neu("sq.x+"), neu("sq.y-"), dir("")});
  check(g2, geo::Polygon({{-0.5, -0.5}, {0.5, -0.4}, {0.1, 0.0}, {0.4, 0.5}, {-0.4, 0.3}}, "poly"), 0.1, {neu("poly.e1"), dir("")});
  std::vector<std::unique_ptr<geo::Shape>> ch;
  ch.push_back(std::make_unique<geo::Sphere>(2, Vec3{0, 0, 0}, 0.55, "outer"));
  ch.push_back(std::make_unique<geo::Box>(2, Vec3{-0.15, -0.1, 0}, Vec3{0.2, 0.15, 0}, "hole"));
  check(g2, geo::Csg(2, geo::CsgOp::subtract, std::move(ch)), 0.1, {neu("hole"), dir("outer")});
  Grid g3 = grid(3, 32, -0.8, 1.6);
  check(g3, geo::Sphere(3, {0, 0, 0}, 0.5, "ball"), 0.15, {neu("", "z > 0.1"), dir("")});
  check(g3, geo::Cylinder({0, 0, 0}, 0.4, 0.4, 2, "can"), 0.15, {neu("can.side"), dir("")});
}

// Rasters: files of every kind reproduce the exact disk/sphere boundary within the stated voxelisation error.
TEST(GeometryShapes, RasterDiskAndSphere) {
  const int n = 256;
  geo::Raster aa, bin;  // a disk r = 0.5 on [-0.6, 0.6]^2: anti-aliased (4x4 coverage) and binary, dark inside
  aa.dim = bin.dim = 2;
  aa.n = bin.n = {n, n, 1};
  aa.values.resize(n * n);
  bin.values.resize(n * n);
  const double px = 1.2 / n;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      int cover = 0;
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) {
          double x = -0.6 + (i + (a + 0.5) / 4) * px, y = -0.6 + (j + (b + 0.5) / 4) * px;
          cover += x * x + y * y <= 0.25;
        }
      aa.values[std::size_t(j * n + i)] = float(std::lround(255.0 * (1 - cover / 16.0)));
      double x = -0.6 + (i + 0.5) * px, y = -0.6 + (j + 0.5) * px;
      bin.values[std::size_t(j * n + i)] = x * x + y * y <= 0.25 ? 0.0f : 255.0f;
    }
  geo::write_png(scratch("disk_aa.png"), aa);
  geo::write_pgm(scratch("disk_bin.pgm"), bin);
  geo::Raster rp = geo::read_png(scratch("disk_aa.png"));
  geo::Raster rg = geo::read_pgm(scratch("disk_bin.pgm"));
  EXPECT_EQ(rp.n[0], n);
  EXPECT_EQ(rp.full_scale, 255);
  EXPECT_EQ(rp.values, aa.values);  // bottom row first after the round trip
  EXPECT_EQ(rg.values, bin.values);
  geo::RasterShape sa(rp, {-0.6, -0.6, 0}, {0.6, 0.6, 0}, 127.5, true, 1, "img");
  geo::RasterShape sb(rg, {-0.6, -0.6, 0}, {0.6, 0.6, 0}, 127.5, true, 1, "img");
  geo::Sphere exact(2, {0, 0, 0}, 0.5);
  double ea = 0, eb = 0, ena = 0;
  for (int k = 0; k < 360; ++k) {
    const double t = 2 * std::numbers::pi * (k + 0.37) / 360, r = 0.5 + (k % 2 ? 0.04 : -0.04);
    const Vec3 x{r * std::cos(t), r * std::sin(t), 0};
    auto pa = sa.project(x), pb = sb.project(x);
    ea = std::max(ea, std::abs(exact.phi(pa.point)));
    eb = std::max(eb, std::abs(exact.phi(pb.point)));
    const Vec3 dir = (1.0 / geo::norm(x - pa.point)) * (x - pa.point);  // the mirror direction
    ena = std::max(ena, 1 - std::abs(geo::dot(dir, exact.project(pa.point).normal)));
  }
  std::printf("disk as %d^2 image (pixel %.2e): boundary error anti-aliased %.2e (%.3f px), binary %.2e (%.3f px); "
              "mirror direction 1-cos %.1e\n", n, px, ea, ea / px, eb, eb / px, ena);
  EXPECT_LT(ea, 0.25 * px);
  EXPECT_LT(eb, 0.6 * px);
  // A sphere as voxels: .npy (uint8 occupancy) and HDF5 (float), inside above 0.5.
  const int m = 64;
  geo::Raster vox;
  vox.dim = 3;
  vox.n = {m, m, m};
  vox.values.resize(std::size_t(m) * m * m);
  const double vx = 1.2 / m;
  for (int k = 0; k < m; ++k)
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < m; ++i) {
        double x = -0.6 + (i + 0.5) * vx, y = -0.6 + (j + 0.5) * vx, z = -0.6 + (k + 0.5) * vx;
        vox.values[std::size_t((k * m + j) * m + i)] = x * x + y * y + z * z <= 0.25 ? 1.0f : 0.0f;
      }
  geo::write_npy(scratch("ball.npy"), vox, true);
  geo::Raster rn = geo::read_npy(scratch("ball.npy"));
  EXPECT_EQ(rn.values, vox.values);
  {  // the same as float32 in HDF5
    hid_t f = H5Fcreate(scratch("ball.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hsize_t dims[3] = {hsize_t(m), hsize_t(m), hsize_t(m)};
    hid_t sp = H5Screate_simple(3, dims, nullptr);
    hid_t grp = H5Gcreate2(f, "/geometry", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    hid_t ds = H5Dcreate2(f, "/geometry/ball", H5T_IEEE_F32LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(ds, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, vox.values.data());
    H5Dclose(ds);
    H5Gclose(grp);
    H5Sclose(sp);
    H5Fclose(f);
  }
  EXPECT_EQ(geo::read_hdf5(scratch("ball.h5"), "/geometry/ball").values, vox.values);
  EXPECT_NE(error_of([&] { geo::read_hdf5(scratch("ball.h5"), "/geometry/nope"); }).find("no such dataset"), std::string::npos);
  geo::RasterShape sv(rn, {-0.6, -0.6, -0.6}, {0.6, 0.6, 0.6}, 0.5, false, 1, "vox");
  geo::Sphere ball(3, {0, 0, 0}, 0.5);
  double ev = 0;
  for (int k = 0; k < 200; ++k) {
    const double t = std::acos(1 - 2 * (k + 0.5) / 200), ph = k * 2.39996;
    const Vec3 x{0.55 * std::sin(t) * std::cos(ph), 0.55 * std::sin(t) * std::sin(ph), 0.55 * std::cos(t)};
    ev = std::max(ev, std::abs(ball.phi(sv.project(x).point)));
  }
  std::printf("sphere as %d^3 voxels (voxel %.2e): boundary error %.2e (%.3f voxel)\n", m, vx, ev, ev / vx);
  EXPECT_LT(ev, 0.7 * vx);
}

TEST(GeometryShapes, RasterFormatErrors) {
  // RGB PNG: written with libpng's simplified API through a tiny raw header is overkill; a PPM (P6) stands for the
  // colour case of PGM, and a PNG with the wrong signature for an unreadable one.
  {
    std::ofstream f(scratch("color.ppm"), std::ios::binary);
    f << "P6\n2 2\n255\n" << std::string(12, '\x7f');
  }
  EXPECT_NE(error_of([&] { geo::read_pgm(scratch("color.ppm")); }).find("colour pixmap"), std::string::npos);
  {  // an RGB PNG (libpng directly)
    FILE* fp = std::fopen(scratch("rgb.png").c_str(), "wb");
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png_create_info_struct(png);
    png_init_io(png, fp);
    png_set_IHDR(png, info, 2, 2, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    unsigned char row[6] = {255, 0, 0, 0, 255, 0};
    png_write_row(png, row);
    png_write_row(png, row);
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    std::fclose(fp);
  }
  std::string rgb = error_of([&] { geo::read_png(scratch("rgb.png")); });
  EXPECT_NE(rgb.find("colour type RGB is not supported"), std::string::npos) << rgb;
  {
    std::ofstream f(scratch("not.png"), std::ios::binary);
    f << "GIF89a....";
  }
  EXPECT_NE(error_of([&] { geo::read_png(scratch("not.png")); }).find("not a PNG file"), std::string::npos);
  EXPECT_NE(error_of([&] { geo::read_png(scratch("missing.png")); }).find("cannot open"), std::string::npos);
  {
    std::ofstream f(scratch("f.npy"), std::ios::binary);
    std::string h = "{'descr': '<f8', 'fortran_order': True, 'shape': (2, 2), }";
    while ((10 + h.size() + 1) % 64) h += ' ';
    h += '\n';
    f.write("\x93NUMPY\x01\x00", 8);
    f.put(char(h.size()));
    f.put(0);
    f << h << std::string(32, '\0');
  }
  EXPECT_NE(error_of([&] { geo::read_npy(scratch("f.npy")); }).find("Fortran-ordered"), std::string::npos);
  EXPECT_NE(error_of([&] { geo::read_hdf5(scratch("f.npy"), "/a"); }).find("cannot open as HDF5"), std::string::npos);
}

TEST(GeometryShapes, StlSphereAndBadSurfaces) {
  geo::write_icosphere_stl(scratch("ball.stl"), {0.02, -0.01, 0.03}, 0.5, 4);
  geo::write_icosphere_stl(scratch("ball_ascii.stl"), {0.02, -0.01, 0.03}, 0.5, 2, true);
  geo::StlShape s(scratch("ball.stl"), {}, "ball");
  EXPECT_EQ(s.triangles(), 5120u);
  geo::StlShape a(scratch("ball_ascii.stl"));
  EXPECT_EQ(a.triangles(), 320u);
  geo::Sphere exact(3, {0.02, -0.01, 0.03}, 0.5);
  // Faceting error of a level-4 icosphere: the inscribed-triangle sagitta <= r (1 - cos(edge angle / sqrt 3)).
  const double sag = 0.5 * (1 - std::cos(1.1071487 / 16 / std::sqrt(3.0) * 1.2));
  for (Vec3 x : {Vec3{0.6, 0, 0}, Vec3{0.1, 0.2, -0.1}, Vec3{-0.3, 0.3, 0.35}}) {
    EXPECT_NEAR(s.phi(x), exact.phi(x), sag);
    auto p = s.project(x);
    EXPECT_NEAR(geo::norm(x - p.point), std::abs(p.distance), 1e-12);
  }
  // Scanline classification equals the per-node test.
  Grid g = grid(3, 40, -0.8, 1.6);
  std::vector<std::uint8_t> fast, slow;
  s.contains_nodes(g, 1e-12, false, 1, fast);
  s.geo::Shape::contains_nodes(g, 1e-12, false, 1, slow);
  EXPECT_EQ(fast, slow);
  // Bad surfaces: open (a missing triangle), non-manifold (a fin), not STL at all, missing file.
  auto write_tris = [&](const std::string& name, const std::vector<std::array<Vec3, 3>>& tris) {
    std::ofstream f(scratch(name));
    f << "solid t\n";
    for (const auto& t : tris) {
      f << "facet normal 0 0 0\nouter loop\n";
      for (const auto& v : t) f << "vertex " << v[0] << " " << v[1] << " " << v[2] << "\n";
      f << "endloop\nendfacet\n";
    }
    f << "endsolid t\n";
  };
  Vec3 A{0, 0, 0}, B{1, 0, 0}, C{0, 1, 0}, D{0, 0, 1}, E{-1, 0, 0};
  write_tris("open.stl", {{A, C, B}, {A, B, D}, {B, C, D}});
  // Two closed tetrahedra sharing the edge A-B: four triangles on one edge.
  Vec3 F{1, -1, -1}, G{0.5, -1, 1};
  write_tris("bowtie.stl", {{A, C, B}, {A, B, D}, {B, C, D}, {C, A, D}, {A, F, B}, {A, B, G}, {B, F, G}, {F, A, G}});
  EXPECT_NE(error_of([&] { geo::StlShape(scratch("open.stl")); }).find("not closed"), std::string::npos);
  std::string fin = error_of([&] { geo::StlShape(scratch("bowtie.stl")); });
  EXPECT_NE(fin.find("not manifold"), std::string::npos) << fin;
  (void)E;
  {
    std::ofstream f(scratch("junk.stl"));
    f << "hello world\n";
  }
  EXPECT_NE(error_of([&] { geo::StlShape(scratch("junk.stl")); }).find("junk.stl"), std::string::npos);
  EXPECT_NE(error_of([&] { geo::StlShape(scratch("none.stl")); }).find("cannot open"), std::string::npos);
}
