// Tests of the attachment search (magmas/design/attachment_design.hpp): the NLopt
// optimum against a dense grid search (k = 1 and 2), the constraints (range,
// minimum spacing, fixed tip), the masses' effect on the optimum, Theorem 1 at
// the optimum, and clear errors for infeasible or malformed problems.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "magmas/control/attachment_measure.hpp"
#include "magmas/core/error.hpp"
#include "design_test_support.hpp"
#include "magmas/design/attachment_design.hpp"

namespace {

using magmas::design_test::expect_input_error;
using magmas::InputError;
using namespace magmas::design;

// The paper's load (experiments/configs/paper.yaml), 2 modes, 1 kg robots.
AttachmentProblem paper_problem(int k, double x_min = 0.25, double spacing = 0.3) {
  AttachmentProblem p;
  p.beam = magmas::design_test::kPaperLoad;
  p.modes = 2;
  p.masses.assign(k, 1.0);
  p.x_min = x_min;
  p.min_spacing = spacing;
  return p;
}

struct GridOptimum {
  std::vector<double> x;
  double measure = -1.0;
};

// Dense 1-D grid over x_1 in [lo, hi] (the other positions from `place`), then a
// finer grid of the same size on the two cells around the best point.
template <typename Place>
GridOptimum grid_1d(const AttachmentProblem& p, double lo, double hi, int samples, Place place) {
  GridOptimum best;
  for (int level = 0; level < 2; ++level) {
    const double a = lo, b = hi;
    for (int s = 0; s < samples; ++s) {
      const double x = a + (b - a) * s / (samples - 1);
      const auto pos = place(x);
      const double v = placement_measure(p, pos);
      if (v > best.measure) best = {pos, v};
    }
    const double h = (b - a) / (samples - 1);
    lo = std::max(a, best.x[0] - h);
    hi = std::min(b, best.x[0] + h);
  }
  return best;
}

void expect_matches_grid(const AttachmentDesign& d, const GridOptimum& g) {
  // NLopt's optimum is as good as the grid's and within 1e-3 relative of it.
  EXPECT_GE(d.measure, g.measure * (1.0 - 1e-9));
  EXPECT_LE(std::abs(d.measure - g.measure), 1e-3 * g.measure);
}

void expect_feasible(const AttachmentProblem& p, const std::vector<double>& x) {
  ASSERT_EQ(x.size(), p.masses.size());
  if (!p.fix_tip || x.size() > 1) {
    EXPECT_GE(x.front(), p.x_min - 1e-12);
  }
  EXPECT_LE(x.back(), p.beam.length);
  for (std::size_t r = 1; r < x.size(); ++r) EXPECT_GE(x[r] - x[r - 1], p.min_spacing - 1e-12) << "robot " << r;
  if (p.fix_tip) {
    EXPECT_EQ(x.back(), p.beam.length);
  }
}

// ---------------------------------------------------------------------------
// The optimum, confirmed by a grid search.

TEST(AttachmentDesign, OneRobotMatchesDenseGrid) {
  const auto p = paper_problem(1);
  const auto d = design_attachment(p);
  ASSERT_EQ(d.status, DesignStatus::kSuccess) << d.message;
  ASSERT_EQ(d.positions.size(), 1u);
  const auto g = grid_1d(p, p.x_min, p.beam.length, 801, [](double x) { return std::vector<double>{x}; });
  expect_matches_grid(d, g);
  EXPECT_NEAR(d.positions[0], g.x[0], 1e-3 * p.beam.length);
  // For one robot and two modes the optimum is where the two modes' gains are equal.
  ASSERT_EQ(d.mode_gains.size(), 2);
  EXPECT_NEAR(d.mode_gains(0), d.mode_gains(1), 1e-6 * d.measure);
  EXPECT_EQ(d.evaluations, d.global_evaluations + d.local_evaluations);
  EXPECT_GT(d.global_evaluations, 0);
  EXPECT_EQ(d.algorithm, "DIRECT_L + COBYLA (epigraph)");
  // Theorem 1 at the optimum: every condition holds, (16) is controllable.
  EXPECT_TRUE(d.design.satisfied);
  EXPECT_TRUE(d.control.satisfied);
  EXPECT_TRUE(d.physical.satisfied);
  EXPECT_TRUE(d.controllable);
  EXPECT_EQ(d.rank, 4);
}

TEST(AttachmentDesign, TwoRobotsMatchDenseGrid) {
  const auto p = paper_problem(2);
  const auto d = design_attachment(p);
  ASSERT_EQ(d.status, DesignStatus::kSuccess) << d.message;
  expect_feasible(p, d.positions);
  // Grid over the feasible triangle x2 - x1 >= d (measure_map), then a finer
  // grid on the cells around its best point.
  const int n = 41;
  const auto map = measure_map(p, n);
  Eigen::Index bi = 0, bj = 0;
  double best = -1.0;
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j)
      if (!std::isnan(map.measure(i, j)) && map.measure(i, j) > best) {
        best = map.measure(i, j);
        bi = i;
        bj = j;
      }
  // The map and placement_measure agree (same placement, same number).
  EXPECT_DOUBLE_EQ(best, placement_measure(p, {map.x(bi), map.x(bj)}));
  const double h = map.x(1) - map.x(0);
  GridOptimum g{{map.x(bi), map.x(bj)}, best};
  const int fine = 25;
  for (int a = 0; a < fine; ++a)
    for (int b = 0; b < fine; ++b) {
      const double x1 = std::clamp(map.x(bi) - h + 2 * h * a / (fine - 1), p.x_min, p.beam.length);
      const double x2 = std::clamp(map.x(bj) - h + 2 * h * b / (fine - 1), p.x_min, p.beam.length);
      if (x2 - x1 < p.min_spacing) continue;
      const double v = placement_measure(p, {x1, x2});
      if (v > g.measure) g = {{x1, x2}, v};
    }
  expect_matches_grid(d, g);
  EXPECT_NEAR(d.positions[0], g.x[0], 0.02);
  EXPECT_NEAR(d.positions[1], g.x[1], 0.02);
  EXPECT_TRUE(d.controllable);
  // Two robots do better than one.
  EXPECT_GT(d.measure, design_attachment(paper_problem(1)).measure);
}

TEST(AttachmentDesign, OtherAlgorithmsFindTheSameOneRobotOptimum) {
  const auto p = paper_problem(1);
  const auto reference = design_attachment(p);
  for (const std::string global : {"CRS2", "MLSL"})
    for (const std::string local : {"COBYLA", "BOBYQA"}) {
      SearchOptions o;
      o.global_algorithm = global;
      o.local_algorithm = local;
      const auto d = design_attachment(p, o);
      EXPECT_NE(d.status, DesignStatus::kFailed) << global << " + " << local << ": " << d.message;
      EXPECT_NEAR(d.measure, reference.measure, 1e-3 * reference.measure) << global << " + " << local;
      EXPECT_NE(d.algorithm.find(global), std::string::npos);
      // Fixed seed: the randomised algorithms are reproducible.
      EXPECT_DOUBLE_EQ(design_attachment(p, o).measure, d.measure) << global << " + " << local;
    }
}

TEST(AttachmentDesign, GramianMeasureSearchMatchesItsGrid) {
  // The finite-horizon variant has no epigraph form: COBYLA (or BOBYQA) polishes mu directly.
  auto p = paper_problem(1);
  p.measure.kind = magmas::control::AttachmentMeasureKind::kGramianMinEigenvalue;
  for (const std::string local : {"COBYLA", "BOBYQA"}) {
    SearchOptions o;
    o.local_algorithm = local;
    const auto d = design_attachment(p, o);
    ASSERT_NE(d.status, DesignStatus::kFailed) << d.message;
    EXPECT_EQ(d.algorithm, "DIRECT_L + " + local);
    const auto g = grid_1d(p, p.x_min, p.beam.length, 201, [](double x) { return std::vector<double>{x}; });
    expect_matches_grid(d, g);
  }
}

TEST(AttachmentDesign, StagesAndStatus) {
  const auto p = paper_problem(2);
  SearchOptions o;
  o.local_algorithm = "NONE";
  const auto global_only = design_attachment(p, o);
  EXPECT_EQ(global_only.local_evaluations, 0);
  EXPECT_EQ(global_only.algorithm, "DIRECT_L");
  EXPECT_DOUBLE_EQ(global_only.measure, global_only.global_measure);
  // Polishing only improves on the global stage; a tiny cap is reported as such.
  o = {};
  o.local_evaluations = 3;
  const auto capped = design_attachment(p, o);
  EXPECT_EQ(capped.status, DesignStatus::kEvaluationLimit) << capped.message;
  EXPECT_GE(capped.measure, capped.global_measure);
  expect_feasible(p, capped.positions);
  const auto full = design_attachment(p);
  EXPECT_GE(full.measure, full.global_measure);
  EXPECT_GE(full.measure, capped.measure);
  // A larger global budget is used as given.
  o = {};
  o.global_evaluations = 900;
  EXPECT_EQ(design_attachment(p, o).global_evaluations, 900);
}

// ---------------------------------------------------------------------------
// The search uses the modes with the robots' masses.

TEST(AttachmentDesign, RobotMassMovesTheOptimum) {
  // With bare-beam modes the optimum could not depend on the robot's mass.
  auto light = paper_problem(1), heavy = paper_problem(1);
  light.masses = {0.05};
  heavy.masses = {2.0};
  const auto dl = design_attachment(light), dh = design_attachment(heavy);
  EXPECT_GT(std::abs(dl.positions[0] - dh.positions[0]), 0.05);
  // The reported measure and frequencies are those of the loaded beam at the optimum.
  const auto e = magmas::control::evaluate_attachment(heavy.beam, {{dh.positions[0], 2.0}}, 2);
  EXPECT_DOUBLE_EQ(dh.measure, e.measure);
  EXPECT_DOUBLE_EQ(dh.frequencies_hz(0), e.beam.frequencies_hz()(0));
  const auto bare = magmas::ModalBeam::build(heavy.beam, {}, 2);
  EXPECT_LT(dh.frequencies_hz(0), 0.9 * bare.frequencies_hz()(0));
  const double bare_measure =
      std::min(std::pow(bare.shape(0, dh.positions[0]), 2), std::pow(bare.shape(1, dh.positions[0]), 2));
  EXPECT_GT(std::abs(bare_measure - dh.measure), 0.1 * dh.measure);
  // Each confirmed by its own grid.
  for (const auto* q : {&light, &heavy}) {
    const auto& d = q == &light ? dl : dh;
    expect_matches_grid(d, grid_1d(*q, q->x_min, q->beam.length, 401, [](double x) { return std::vector<double>{x}; }));
  }
}

// ---------------------------------------------------------------------------
// Constraints.

TEST(AttachmentDesign, RangeSpacingAndFixedTipAreRespected) {
  // x_min beyond the free optimum (about 1.12 m): the range bound is active.
  {
    const auto p = paper_problem(1, 1.6);
    const auto d = design_attachment(p);
    expect_feasible(p, d.positions);
    const auto g = grid_1d(p, p.x_min, p.beam.length, 401, [](double x) { return std::vector<double>{x}; });
    expect_matches_grid(d, g);
  }
  // Three robots with a wide spacing: spacing constraints are active at the optimum.
  {
    const auto p = paper_problem(3, 0.25, 0.6);
    const auto d = design_attachment(p);
    ASSERT_NE(d.status, DesignStatus::kFailed) << d.message;
    expect_feasible(p, d.positions);
    bool active = false;
    for (std::size_t r = 1; r < 3; ++r) active |= d.positions[r] - d.positions[r - 1] < p.min_spacing + 1e-6;
    EXPECT_TRUE(active) << d.positions[0] << ", " << d.positions[1] << ", " << d.positions[2];
  }
  // Two robots, the last fixed at the tip: a 1-D search over x_1 in [x_min, L - d].
  {
    auto p = paper_problem(2, 0.25, 0.3);
    p.fix_tip = true;
    p.masses = {0.8, 1.2};
    const auto d = design_attachment(p);
    ASSERT_EQ(d.status, DesignStatus::kSuccess) << d.message;
    expect_feasible(p, d.positions);
    const double L = p.beam.length;
    const auto g = grid_1d(p, p.x_min, L - p.min_spacing, 801, [L](double x) { return std::vector<double>{x, L}; });
    expect_matches_grid(d, g);
    EXPECT_EQ(d.masses, p.masses);
  }
  // One robot fixed at the tip: nothing to search, one evaluation.
  {
    auto p = paper_problem(1);
    p.fix_tip = true;
    const auto d = design_attachment(p);
    ASSERT_EQ(d.status, DesignStatus::kSuccess);
    EXPECT_EQ(d.positions, std::vector<double>{2.5});
    EXPECT_EQ(d.evaluations, 1);
    EXPECT_DOUBLE_EQ(d.measure, placement_measure(p, {2.5}));
  }
  // Robots that just fit: a single feasible placement.
  {
    const auto p = paper_problem(3, 1.5, 0.5);  // 1.5, 2.0, 2.5
    const auto d = design_attachment(p);
    ASSERT_EQ(d.status, DesignStatus::kSuccess);
    ASSERT_EQ(d.positions.size(), 3u);
    EXPECT_NEAR(d.positions[0], 1.5, 1e-12);
    EXPECT_NEAR(d.positions[1], 2.0, 1e-12);
    EXPECT_NEAR(d.positions[2], 2.5, 1e-12);
  }
}

TEST(AttachmentDesign, UnitCubeMapIsOntoTheFeasibleSet) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (bool fix : {false, true}) {
    auto p = paper_problem(3, 0.4, 0.35);
    p.fix_tip = fix;
    const int n = free_robots(p);
    EXPECT_EQ(n, fix ? 2 : 3);
    const double top = fix ? p.beam.length - p.min_spacing : p.beam.length;
    const double S = top - p.x_min - (n - 1) * p.min_spacing;
    for (int t = 0; t < 50; ++t) {
      std::vector<double> u(n);
      for (double& v : u) v = U(rng);
      const auto x = placement_from_unit(p, u);
      expect_feasible(p, x);
      // Inverse: s_j = (x_j - x_min - j d) / S reproduces the sorted u.
      std::sort(u.begin(), u.end());
      for (int j = 0; j < n; ++j) EXPECT_NEAR((x[j] - p.x_min - j * p.min_spacing) / S, u[j], 1e-12);
    }
    // The corners reach the bounds.
    const auto lo = placement_from_unit(p, std::vector<double>(n, 0.0));
    EXPECT_NEAR(lo[0], p.x_min, 1e-12);
    const auto hi = placement_from_unit(p, std::vector<double>(n, 1.0));
    EXPECT_NEAR(hi[n - 1], top, 1e-12);
  }
}

// ---------------------------------------------------------------------------
// Figures' data.

TEST(AttachmentDesign, ProfileAndMapShowNodesAndTheMeasure) {
  const auto p = paper_problem(1);
  const auto prof = measure_profile(p, 41);
  ASSERT_EQ(prof.x.size(), 41);
  ASSERT_EQ(prof.mode_gains.rows(), 41);
  ASSERT_EQ(prof.nodes.size(), 2u);
  EXPECT_TRUE(prof.nodes[0].empty());
  ASSERT_EQ(prof.nodes[1].size(), 1u);
  EXPECT_NEAR(prof.nodes[1][0] / 2.5, 0.7834, 1e-4);  // the bare mode-2 node
  EXPECT_LT(placement_measure(p, {prof.nodes[1][0]}), 1e-20);
  for (Eigen::Index s = 0; s < prof.x.size(); ++s) {
    EXPECT_DOUBLE_EQ(prof.measure(s), prof.mode_gains.row(s).minCoeff());
    EXPECT_DOUBLE_EQ(prof.measure(s), placement_measure(p, {prof.x(s)}));
  }
  const auto map = measure_map(paper_problem(2), 12);
  for (Eigen::Index i = 0; i < 12; ++i)
    for (Eigen::Index j = 0; j < 12; ++j) {
      const bool feasible = map.x(j) - map.x(i) >= 0.3;
      EXPECT_EQ(std::isnan(map.measure(i, j)), !feasible) << i << ", " << j;
      if (feasible) {
        EXPECT_GE(map.measure(i, j), 0.0);
      }
    }
}

// ---------------------------------------------------------------------------
// Infeasible and malformed problems.

TEST(AttachmentDesign, InfeasibleConstraintsAreClearErrors) {
  // 3 robots 1.2 m apart from 0.25 m need 2.65 m > L = 2.5 m.
  expect_input_error([] { design_attachment(paper_problem(3, 0.25, 1.2)); },
                     "3 robots with min spacing d = 1.2 m do not fit: x_min + (n - 1) d = 0.25 + 2 * 1.2 = 2.65 m "
                     "exceeds L = 2.5 m");
  {
    auto p = paper_problem(3, 0.25, 1.2);
    p.fix_tip = true;  // 2 free robots need 1.45 m > L - d = 1.3 m
    expect_input_error([&] { design_attachment(p); }, "exceeds L - d = 1.3 m (the last robot fixed at the tip)");
  }
  expect_input_error([] { design_attachment(paper_problem(1, 2.6)); }, "x_min = 2.6 m, expected in (0, L = 2.5 m]");
  expect_input_error([] { design_attachment(paper_problem(1, 0.0)); }, "x_min = 0 m");
  expect_input_error([] { design_attachment(paper_problem(2, 0.25, -0.1)); }, "min spacing = -0.1 m");
  expect_input_error([] { design_attachment(paper_problem(0)); }, "robots = 0");
  {
    auto p = paper_problem(2);
    p.masses[1] = 0.0;
    expect_input_error([&] { design_attachment(p); }, "mass of robot 2 = 0 kg");
    p = paper_problem(1);
    p.modes = 0;
    expect_input_error([&] { design_attachment(p); }, "modes = 0");
    p = paper_problem(1);
    p.beam.EI = -1.0;
    expect_input_error([&] { design_attachment(p); }, "EI = -1");
    p = paper_problem(1);
    p.measure.kind = magmas::control::AttachmentMeasureKind::kGramianMinEigenvalue;
    p.measure.horizon = std::nan("");
    expect_input_error([&] { design_attachment(p); }, "Gramian horizon = nan");
  }
  SearchOptions o;
  o.global_algorithm = "STOGO";
  expect_input_error([&] { design_attachment(paper_problem(1), o); }, "global algorithm 'STOGO'");
  o = {};
  o.local_algorithm = "SLSQP";
  expect_input_error([&] { design_attachment(paper_problem(1), o); }, "local algorithm 'SLSQP'");
  o = {};
  o.global_evaluations = -5;
  expect_input_error([&] { design_attachment(paper_problem(1), o); }, "global evaluations = -5");
}

TEST(AttachmentDesign, BadSizesAreClearErrors) {
  const auto p2 = paper_problem(2);
  expect_input_error([&] { placement_from_unit(p2, {0.5}); }, "1 unit coordinates, expected 2");
  expect_input_error([&] { placement_measure(p2, {1.0, 2.0, 2.5}); }, "3 positions, expected one per robot (2)");
  expect_input_error([&] { measure_profile(p2, 10); }, "needs k = 1 robot, got 2");
  expect_input_error([&] { measure_profile(paper_problem(1), 1); }, "profile samples = 1");
  expect_input_error([&] { measure_map(paper_problem(1), 10); }, "needs k = 2 robots without a fixed tip, got k = 1");
  auto tip = p2;
  tip.fix_tip = true;
  expect_input_error([&] { measure_map(tip, 10); }, "with the tip fixed");
  expect_input_error([&] { measure_map(p2, 1); }, "map samples = 1");
}

}  // namespace
