// Test helper: compares every floating-point dataset of two HDF5 files, max|a-b| / max|b| per dataset against a tolerance.
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

struct Names {
  std::vector<std::string> list;
};

herr_t collect(hid_t, const char* name, const H5O_info_t* info, void* data) {
  if (info->type == H5O_TYPE_DATASET) static_cast<Names*>(data)->list.push_back(name);
  return 0;
}

bool read(hid_t file, const std::string& name, std::vector<double>& out, bool& is_float) {
  hid_t ds = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  if (ds < 0) return false;
  hid_t type = H5Dget_type(ds);
  is_float = H5Tget_class(type) == H5T_FLOAT;
  H5Tclose(type);
  if (is_float) {
    hid_t space = H5Dget_space(ds);
    hssize_t n = H5Sget_simple_extent_npoints(space);
    H5Sclose(space);
    out.resize(std::size_t(std::max<hssize_t>(n, 0)));
    if (n > 0 && H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) {
      H5Dclose(ds);
      return false;
    }
  }
  H5Dclose(ds);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s A.h5 B.h5 [tolerance=1e-12] [dataset-substring]\n", argv[0]);
    return 2;
  }
  const double tol = argc > 3 ? std::atof(argv[3]) : 1e-12;
  const std::string only = argc > 4 ? argv[4] : "";
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t a = H5Fopen(argv[1], H5F_ACC_RDONLY, H5P_DEFAULT), b = H5Fopen(argv[2], H5F_ACC_RDONLY, H5P_DEFAULT);
  if (a < 0 || b < 0) {
    std::fprintf(stderr, "h5_compare: cannot open %s\n", a < 0 ? argv[1] : argv[2]);
    return 2;
  }
  Names na, nb;
  H5Ovisit2(a, H5_INDEX_NAME, H5_ITER_INC, collect, &na, H5O_INFO_BASIC);
  H5Ovisit2(b, H5_INDEX_NAME, H5_ITER_INC, collect, &nb, H5O_INFO_BASIC);
  int bad = 0, compared = 0;
  double worst = 0;
  for (const std::string& n : nb.list) {
    if (!only.empty() && n.find(only) == std::string::npos) continue;
    if (std::find(na.list.begin(), na.list.end(), n) == na.list.end()) {
      std::fprintf(stderr, "h5_compare: %s missing in %s\n", n.c_str(), argv[1]);
      ++bad;
      continue;
    }
    std::vector<double> x, y;
    bool fx = false, fy = false;
    if (!read(a, n, x, fx) || !read(b, n, y, fy)) {
      std::fprintf(stderr, "h5_compare: cannot read %s\n", n.c_str());
      ++bad;
      continue;
    }
    if (!fx || !fy) continue;
    if (x.size() != y.size()) {
      std::fprintf(stderr, "h5_compare: %s: %zu vs %zu values\n", n.c_str(), x.size(), y.size());
      ++bad;
      continue;
    }
    double d = 0, m = 0;
    std::size_t at = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (!std::isfinite(x[i]) || !std::isfinite(y[i])) d = INFINITY;
      if (std::abs(x[i] - y[i]) > d) {
        d = std::abs(x[i] - y[i]);
        at = i;
      }
      m = std::max(m, std::abs(y[i]));
    }
    const double rel = m > 0 ? d / m : d;
    worst = std::max(worst, rel);
    ++compared;
    if (!(rel <= tol)) {
      std::fprintf(stderr, "h5_compare: %s: relative difference %.3e > %.1e (largest at flat index %zu: %.17g vs %.17g)\n",
                   n.c_str(), rel, tol, at, x[at], y[at]);
      ++bad;
    }
  }
  H5Fclose(a);
  H5Fclose(b);
  if (compared == 0) {
    std::fprintf(stderr, "h5_compare: no floating-point dataset compared\n");
    return 1;
  }
  std::printf("h5_compare: %d datasets, max relative difference %.3e (tolerance %.1e)%s\n", compared, worst, tol,
              bad ? " FAILED" : "");
  return bad ? 1 : 0;
}
