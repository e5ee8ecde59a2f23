// Checkpoint files: bit-exact round trip, atomic write, and clear errors for missing, damaged and foreign files.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include "horizon/core/errors.hpp"
#include "horizon/io/checkpoint.hpp"

namespace fs = std::filesystem;
using horizon::RuntimeError;
using horizon::io::Checkpoint;
using horizon::io::read_checkpoint;
using horizon::io::write_checkpoint;

namespace {

fs::path fresh_dir(const std::string& tag) {
  std::random_device rd;
  fs::path d = fs::temp_directory_path() / ("horizon-io-ckpt-" + tag + "-" + std::to_string(::getpid()) + "-" +
                                            std::to_string(rd()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void spit(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary | std::ios::trunc) << s; }

std::uint64_t bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

double from_bits(std::uint64_t b) {
  double x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}

Checkpoint sample() {
  Checkpoint c;
  std::mt19937_64 rng(42);
  std::vector<double> u(3000);
  for (double& x : u) x = from_bits(rng());  // arbitrary bit patterns, NaN payloads included
  u[0] = -0.0;
  u[1] = std::numeric_limits<double>::denorm_min();
  u[2] = std::numeric_limits<double>::infinity();
  u[3] = std::numeric_limits<double>::quiet_NaN();
  u[4] = 0.1;
  c.arrays["u"] = u;
  c.arrays["w"] = {1.0, 2.0, 3.0};
  c.arrays["empty"] = {};
  c.scalars["time"] = 0.1 + 0.2;
  c.scalars["neg_zero"] = -0.0;
  c.scalars["nan"] = from_bits(0x7ff8dead'beef0001ULL);
  c.integers["step"] = 1234567890123LL;
  c.integers["min"] = std::numeric_limits<std::int64_t>::min();
  c.integers["max"] = std::numeric_limits<std::int64_t>::max();
  c.strings["deck_hash"] = "3f2a9c";
  c.strings["empty"] = "";
  c.strings["binary"] = std::string("a\0b\0\0", 5);
  c.strings["deck"] = std::string(100000, 'x') + "\n";  // larger than the compact limit
  return c;
}

void expect_bit_equal(const Checkpoint& a, const Checkpoint& b) {
  ASSERT_EQ(a.arrays.size(), b.arrays.size());
  for (const auto& [k, v] : a.arrays) {
    ASSERT_TRUE(b.arrays.count(k)) << k;
    const auto& w = b.arrays.at(k);
    ASSERT_EQ(v.size(), w.size()) << k;
    for (std::size_t i = 0; i < v.size(); ++i) ASSERT_EQ(bits(v[i]), bits(w[i])) << k << "[" << i << "]";
  }
  ASSERT_EQ(a.scalars.size(), b.scalars.size());
  for (const auto& [k, v] : a.scalars) {
    ASSERT_TRUE(b.scalars.count(k)) << k;
    EXPECT_EQ(bits(v), bits(b.scalars.at(k))) << k;
  }
  EXPECT_EQ(a.integers, b.integers);
  EXPECT_EQ(a.strings, b.strings);
}

/// Asserts that reading `p` throws a RuntimeError whose message names the file and contains `needle`.
void expect_read_error(const fs::path& p, const std::string& needle) {
  try {
    read_checkpoint(p);
    ADD_FAILURE() << "no error reading " << p;
  } catch (const RuntimeError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(p.string()), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
}

}  // namespace

TEST(Checkpoint, RoundTripIsBitExact) {
  const fs::path dir = fresh_dir("rt");
  const fs::path p = dir / "ckpt.h5";
  const Checkpoint c = sample();
  write_checkpoint(p, c);
  EXPECT_FALSE(fs::exists(dir / "ckpt.h5.tmp"));
  expect_bit_equal(c, read_checkpoint(p));

  // Overwriting replaces the whole content.
  Checkpoint small;
  small.scalars["time"] = 2.5;
  write_checkpoint(p, small);
  expect_bit_equal(small, read_checkpoint(p));
  fs::remove_all(dir);
}

TEST(Checkpoint, LayoutIsReadableWithTheHdf5CApi) {
  const fs::path dir = fresh_dir("layout");
  const fs::path p = dir / "ckpt.h5";
  Checkpoint c;
  c.arrays["u"] = {1.5, -2.5};
  c.scalars["time"] = 0.75;
  c.integers["step"] = 9;
  c.strings["version"] = "0.1.0";
  write_checkpoint(p, c);

  hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  hid_t a = H5Aopen(f, "format", H5P_DEFAULT);
  ASSERT_GE(a, 0);
  hid_t t = H5Aget_type(a);
  std::string fmt(H5Tget_size(t), '\0');
  H5Aread(a, t, fmt.data());
  EXPECT_EQ(fmt, "horizon-checkpoint-1");
  H5Tclose(t);
  H5Aclose(a);

  double u[2] = {0, 0}, time = 0;
  std::int64_t step = 0;
  hid_t d = H5Dopen2(f, "/arrays/u", H5P_DEFAULT);
  ASSERT_GE(d, 0);
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, u);
  H5Dclose(d);
  d = H5Dopen2(f, "/scalars/time", H5P_DEFAULT);
  ASSERT_GE(d, 0);
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &time);
  H5Dclose(d);
  d = H5Dopen2(f, "/integers/step", H5P_DEFAULT);
  ASSERT_GE(d, 0);
  H5Dread(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &step);
  H5Dclose(d);
  EXPECT_GT(H5Lexists(f, "/strings/version", H5P_DEFAULT), 0);
  H5Fclose(f);
  EXPECT_EQ(u[0], 1.5);
  EXPECT_EQ(u[1], -2.5);
  EXPECT_EQ(time, 0.75);
  EXPECT_EQ(step, 9);
  fs::remove_all(dir);
}

TEST(Checkpoint, MissingFileIsARuntimeError) {
  const fs::path dir = fresh_dir("missing");
  expect_read_error(dir / "nope.h5", "no such file");
  fs::remove_all(dir);
}

TEST(Checkpoint, TruncatedFileIsARuntimeError) {
  const fs::path dir = fresh_dir("trunc");
  const fs::path p = dir / "ckpt.h5";
  write_checkpoint(p, sample());
  const std::string full = slurp(p);
  ASSERT_GT(full.size(), 1000u);
  for (std::size_t keep : {full.size() / 2, full.size() - 100, std::size_t(100), std::size_t(4), std::size_t(0)}) {
    spit(p, full.substr(0, keep));
    EXPECT_THROW(read_checkpoint(p), RuntimeError) << "kept " << keep << " of " << full.size() << " bytes";
  }
  fs::remove_all(dir);
}

TEST(Checkpoint, CorruptedArrayDataFailsTheChecksum) {
  const fs::path dir = fresh_dir("flip");
  const fs::path p = dir / "ckpt.h5";
  Checkpoint c;
  c.arrays["u"].assign(1000, 0.0);
  c.arrays["u"][500] = 1234.5678;
  write_checkpoint(p, c);
  std::string bytes = slurp(p);
  const double marker = 1234.5678;
  const std::size_t at = bytes.find(std::string(reinterpret_cast<const char*>(&marker), sizeof marker));
  ASSERT_NE(at, std::string::npos);
  bytes[at + 3] = static_cast<char>(bytes[at + 3] ^ 0x10);
  spit(p, bytes);
  expect_read_error(p, "/arrays/u");
  fs::remove_all(dir);
}

TEST(Checkpoint, ForeignFilesAreRejected) {
  const fs::path dir = fresh_dir("foreign");
  // Not HDF5 at all.
  spit(dir / "text.h5", "this is not an HDF5 file\n");
  expect_read_error(dir / "text.h5", "not an HDF5 file");
  // HDF5 without the format attribute.
  const fs::path plain = dir / "plain.h5";
  hid_t f = H5Fcreate(plain.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  H5Fclose(f);
  expect_read_error(plain, "not a Horizon checkpoint");
  // HDF5 with a different format string.
  const fs::path other = dir / "other.h5";
  f = H5Fcreate(other.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, 5);
  hid_t s = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(f, "format", t, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, t, "other");
  H5Aclose(a);
  H5Sclose(s);
  H5Tclose(t);
  H5Fclose(f);
  expect_read_error(other, "format is 'other'");
  // A directory.
  expect_read_error(dir, "no such file");
  fs::remove_all(dir);
}

TEST(Checkpoint, WriteFailuresAreRuntimeErrorsAndLeaveNoTemporary) {
  const fs::path dir = fresh_dir("wfail");
  Checkpoint c;
  c.scalars["time"] = 1;
  EXPECT_THROW(write_checkpoint(dir / "no" / "such" / "dir" / "c.h5", c), RuntimeError);
  c.arrays["a/b"] = {1.0};
  try {
    write_checkpoint(dir / "c.h5", c);
    ADD_FAILURE() << "no error";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("a/b"), std::string::npos) << e.what();
  }
  // The destination is a non-empty directory: the rename fails after the file was written.
  fs::create_directories(dir / "busy.h5" / "x");
  c.arrays.clear();
  EXPECT_THROW(write_checkpoint(dir / "busy.h5", c), RuntimeError);
  EXPECT_FALSE(fs::exists(dir / "busy.h5.tmp"));
  fs::remove_all(dir);
}
