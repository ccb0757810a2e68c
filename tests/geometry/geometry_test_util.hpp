// Shared checks for the geometry tests.
#pragma once

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <numbers>
#include <string>

#include "fmpc/common/error.hpp"
#include "fmpc/geometry/builders.hpp"
#include "fmpc/geometry/path.hpp"
#include "fmpc/geometry/speed_profile.hpp"
#include "support/test_paths.hpp"

namespace fmpc::geometry::testing {

inline constexpr double kPi = std::numbers::pi;

/// Tolerances of the finite-difference consistency check (central
/// differences with step `h` [m]). Each is absolute, in the unit of the
/// derivative compared.
struct ConsistencyTolerances {
  // Measured worst cases (h = 1e-3 m) on the test paths are ~5x below these:
  // FD truncation (third derivative x h^2/6) and rounding (1e-16 |f| / h) dominate.
  double h = 1e-3;             ///< FD step [m]
  double unit_tangent = 1e-8;  ///< |dx/ds - cos psi|, |dy/ds - sin psi| [-]
  double heading = 1e-8;       ///< |atan2(dy, dx) - psi| (mod 2 pi) [rad]
  double kappa = 5e-9;         ///< |dpsi/ds - kappa| [1/m]
  double dkappa = 1e-9;        ///< |dkappa/ds - kappa'| [1/m^2]
  double ddkappa = 2e-8;       ///< |dkappa'/ds - kappa''| [1/m^3]
};

/// At stations s = begin, begin + step, ... < end: the path's derivatives
/// agree with central differences of the path itself.
inline void ExpectSelfConsistent(const Path& path, double begin, double end, double step,
                                 const ConsistencyTolerances& tol = {}) {
  double worst[5] = {0, 0, 0, 0, 0};
  for (double s = begin; s < end; s += step) {
    const PathSample p = path.Sample(s);
    const PathSample a = path.Sample(s - tol.h);
    const PathSample b = path.Sample(s + tol.h);
    const double dx = (b.x - a.x) / (2 * tol.h), dy = (b.y - a.y) / (2 * tol.h);
    const double e[5] = {std::max(std::abs(dx - std::cos(p.psi)), std::abs(dy - std::sin(p.psi))),
                         std::abs(std::remainder(std::atan2(dy, dx) - p.psi, 2 * kPi)),
                         std::abs((b.psi - a.psi) / (2 * tol.h) - p.kappa),
                         std::abs((b.kappa - a.kappa) / (2 * tol.h) - p.dkappa),
                         std::abs((b.dkappa - a.dkappa) / (2 * tol.h) - p.ddkappa)};
    for (int k = 0; k < 5; ++k) worst[k] = std::max(worst[k], e[k]);
  }
  EXPECT_LE(worst[0], tol.unit_tangent) << "dx/ds vs cos psi";
  EXPECT_LE(worst[1], tol.heading) << "heading of (dx, dy) vs psi";
  EXPECT_LE(worst[2], tol.kappa) << "dpsi/ds vs kappa";
  EXPECT_LE(worst[3], tol.dkappa) << "dkappa/ds vs dkappa";
  EXPECT_LE(worst[4], tol.ddkappa) << "ddkappa FD vs ddkappa";
}

/// Tolerances of ExpectNodesConsistent (absolute, in the unit compared).
/// Measured worst cases: 6e-9, 4.6e-8, 2.3e-6 (the four tracks, ℓ = 6 m).
struct NodeTolerances {
  double kappa = 1e-8;    ///< |Dψ − κ| [1/m]
  double dkappa = 2e-7;   ///< |Dκ − κ'| [1/m²]
  double ddkappa = 5e-6;  ///< |Dκ' − κ''| [1/m³]
};

/// The node table's κ, κ', κ'' against 5-point differences
/// D f_k = (f_{k−2} − 8 f_{k−1} + 8 f_{k+1} − f_{k+2}) / (12 h) of the node
/// values ψ, κ, κ' themselves (uniform stations required). Unlike
/// ExpectSelfConsistent this never evaluates the Hermite interpolant, so it
/// checks the builder's node derivatives, not the interpolation identities.
/// Truncation is h⁴ f⁽⁵⁾ / 30; for a smoothing spline a stencil across a
/// spline knot (where the fifth derivative jumps) is O(h · jump) instead.
inline void ExpectNodesConsistent(const Path& path, const NodeTolerances& tol = {}) {
  ASSERT_GE(path.node_count(), 5u);
  double worst[3] = {0, 0, 0};
  for (std::size_t k = 2; k + 2 < path.node_count(); ++k) {
    const PathSample a = path.node(k - 2), b = path.node(k - 1), c = path.node(k);
    const PathSample d = path.node(k + 1), e = path.node(k + 2);
    const double h = 0.25 * (e.s - a.s);
    ASSERT_NEAR(d.s - c.s, h, 1e-9 * path.length()) << "node " << k << ": stations not uniform";
    const auto diff = [h](double fa, double fb, double fd, double fe) {
      return (fa - 8.0 * fb + 8.0 * fd - fe) / (12.0 * h);
    };
    worst[0] = std::max(worst[0], std::abs(diff(a.psi, b.psi, d.psi, e.psi) - c.kappa));
    worst[1] = std::max(worst[1], std::abs(diff(a.kappa, b.kappa, d.kappa, e.kappa) - c.dkappa));
    worst[2] =
        std::max(worst[2], std::abs(diff(a.dkappa, b.dkappa, d.dkappa, e.dkappa) - c.ddkappa));
  }
  EXPECT_LE(worst[0], tol.kappa) << "node differences of psi vs kappa";
  EXPECT_LE(worst[1], tol.dkappa) << "node differences of kappa vs dkappa";
  EXPECT_LE(worst[2], tol.ddkappa) << "node differences of dkappa vs ddkappa";
}

/// The message of the InputError `f` throws ("no error" if none).
inline std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

/// A shipped track, loaded once per test binary with the default options.
inline const Path& Track(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Path>> cache;
  auto& slot = cache[name];
  if (!slot) {
    slot =
        std::make_unique<Path>(LoadTrackCsv(fmpc::testing::SourceFile("tracks/" + name + ".csv")));
  }
  return *slot;
}

/// Writes `text` to a file in the test's temporary directory; returns its path.
inline std::string WriteTempFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "fmpc_geometry_" + name;
  std::ofstream(path) << text;
  return path;
}

}  // namespace fmpc::geometry::testing
