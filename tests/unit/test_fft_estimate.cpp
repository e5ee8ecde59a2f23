// planner: estimate is reproducible within a process: an FFTW_ESTIMATE plan never picks up wisdom measured earlier
// (FFTW would use it), and setting the wisdom aside for it leaves the process's wisdom as it was.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "horizon/engine/fft.hpp"

namespace {

using namespace horizon;
using namespace horizon::engine;

// The process's double wisdom as its set of entries (one per line; export order is the hash table's, not fixed).
std::multiset<std::string> wisdom() {
  char* w = fftw_export_wisdom_to_string();
  std::istringstream in(w ? w : "");
  std::free(w);
  std::multiset<std::string> entries;
  for (std::string line; std::getline(in, line);)
    if (line.find("(fftw_") != std::string::npos) entries.insert(line);
  return entries;
}

Grid grid(std::int64_t nx, std::int64_t ny) {
  Grid g;
  g.dim = 2;
  g.cells = {nx, ny, 1};
  g.spacing = {1.0, 1.0, 1.0};
  return g;
}

// Forward transform of a fixed field with an estimate plan made now; the spectrum's values.
std::vector<double> estimate_transform(const Grid& g) {
  AlignedBuffer b(g.padded_size());
  FftPair p(g, b.data(), 1, Planner::estimate);
  for (std::int64_t n = 0; n < g.padded_size(); ++n) b[n] = std::sin(0.37 * double(n)) + 1e-3 * double(n % 7);
  p.forward();
  return std::vector<double>(b.data(), b.data() + g.padded_size());
}

// The measured plans of these tests stay in the process: the user's on-disk wisdom cache is neither read nor written.
struct NoWisdomCache {
  bool was = fft_settings().wisdom_cache;
  NoWisdomCache() { fft_settings().wisdom_cache = false; }
  ~NoWisdomCache() { fft_settings().wisdom_cache = was; }
};

}  // namespace

TEST(FftEstimate, WisdomSetAsideRestoresTheProcessWisdom) {
  NoWisdomCache no_cache;
  const Grid g = grid(48, 40);
  AlignedBuffer b(g.padded_size());
  FftPair measured(g, b.data(), 1, Planner::measure);  // the process now holds measured wisdom for this size
  const auto before = wisdom();
  ASSERT_FALSE(before.empty());
  {
    WisdomSetAside<double> aside;
    EXPECT_TRUE(wisdom().empty()) << "no measured entry is visible to an estimate plan";
  }
  EXPECT_EQ(wisdom(), before) << "the measured wisdom comes back, without the estimate plans' entries";
  (void)estimate_transform(g);
  EXPECT_EQ(wisdom(), before) << "an estimate FftPair leaves the wisdom as it was";
}

TEST(FftEstimate, AnEstimatePlanIgnoresWisdomMeasuredBefore) {
  // The same field through an estimate plan before and after the process measured plans of every kind for the size:
  // the spectra agree bit for bit (without the set-aside FFTW would reuse the measured plan, which may order the
  // arithmetic differently).
  NoWisdomCache no_cache;
  const Grid g = grid(60, 54);
  fftw_forget_wisdom();
  const std::vector<double> first = estimate_transform(g);
  for (Planner p : {Planner::measure, Planner::patient}) {
    AlignedBuffer b(g.padded_size());
    FftPair measured(g, b.data(), 1, p);
  }
  const std::vector<double> again = estimate_transform(g);
  ASSERT_EQ(first.size(), again.size());
  for (std::size_t n = 0; n < first.size(); ++n) ASSERT_EQ(first[n], again[n]) << "entry " << n;
}
