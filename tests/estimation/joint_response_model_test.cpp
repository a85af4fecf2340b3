// JointResponseModel: the exact discretisation of a delayed joint response against RK4.
#include <gtest/gtest.h>

#include <unsupported/Eigen/MatrixFunctions>

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "common/lti.hpp"
#include "estimation/internal_model.hpp"
#include "internal_model_reference.hpp"

namespace gazestab::est {
namespace {

using test::ReferenceJoint;
using test::command_at;

TEST(JointResponseModel, NeckMatchesTheIdentifiedPlantIncludingTheFractionalDelay) {
  for (const double dt : {0.01, 0.004, 0.001}) {
    const double D = 0.037;  // 10 ms sensing + 27 ms dead time: 3.7 cycles at 100 Hz
    JointResponseModel model = JointResponseModel::second_order(0.978, 0.016, 0.286, D);
    ReferenceJoint ref = ReferenceJoint::second_order(0.978, 0.016, 0.286, D, dt);
    double max_err = 0.0, max_y = 0.0;
    const int cycles = static_cast<int>(std::lround(0.6 / dt));
    for (int k = 0; k < cycles; ++k) {
      const Eigen::Vector3d u = command_at(static_cast<int>(k * dt / 0.01));
      ref.inputs.push_back(u);
      const Eigen::Vector3d y = model.step(u, dt);  // u starts now, at t_k = k dt
      const Eigen::Vector3d y_ref = ref.velocity_at(k * dt);
      max_err = std::max(max_err, (y - y_ref).cwiseAbs().maxCoeff());
      max_y = std::max(max_y, y_ref.cwiseAbs().maxCoeff());
      if (k * dt < 0.05 + D - 1e-9) {
        EXPECT_EQ(y.norm(), 0.0) << "nothing before the delay has passed, k " << k;
      }
    }
    EXPECT_LT(max_err, 1e-7) << "dt " << dt;
    EXPECT_GT(max_y, 0.3) << "the resonance overshoots the 0.3 rad/s step";
  }
}

TEST(JointResponseModel, StepSettlesToTheGainAndAgeShiftsTheDelay) {
  const double dt = 0.01;
  JointResponseModel fresh = JointResponseModel::second_order(0.978, 0.016, 0.286, 0.037);
  JointResponseModel aged = fresh;
  aged.set_input_age_cycles(1);
  const Eigen::Vector3d u(0.5, -0.25, 0.1);  // a step at t_0
  std::vector<Eigen::Vector3d> y_fresh, y_aged;
  for (int k = 0; k < 100; ++k) {
    y_fresh.push_back(fresh.step(u, dt));
    // The same step handed over a cycle late (the previous cycle's command, on the bus since
    // t_0) gives the same response in time: aged at k+1 == fresh at k+1.
    y_aged.push_back(aged.step(k == 0 ? Eigen::Vector3d::Zero() : u, dt));
  }
  for (std::size_t k = 1; k < y_fresh.size(); ++k) {
    EXPECT_LT((y_aged[k] - y_fresh[k]).norm(), 1e-9) << k;
  }
  EXPECT_LT((fresh.velocity() - 0.978 * u).norm(), 1e-6);  // the identified gain
  EXPECT_EQ(fresh.delay_cycles(), 3);
  EXPECT_NEAR(fresh.delay_fraction_s(), 0.007, 1e-12);
  EXPECT_EQ(aged.delay_cycles(), 2);
}

TEST(JointResponseModel, FirstOrderTorsoAndGuards) {
  const double dt = 0.01;
  JointResponseModel torso = JointResponseModel::first_order(1.0, 0.05, 0.010);
  ReferenceJoint ref = ReferenceJoint::first_order(0.05, 0.010, dt);
  double max_err = 0.0;
  for (int k = 0; k < 80; ++k) {
    const Eigen::Vector3d u = command_at(k);
    ref.inputs.push_back(u);
    max_err = std::max(max_err, (torso.step(u, dt) - ref.velocity_at(k * dt)).norm());
  }
  EXPECT_LT(max_err, 1e-7);
  // Non-finite inputs count as zero; a bad dt changes nothing.
  const Eigen::Vector3d before = torso.velocity();
  EXPECT_EQ(torso.step(Eigen::Vector3d::Zero(), 0.0), before);
  EXPECT_EQ(torso.step(Eigen::Vector3d::Zero(), std::nan("")), before);
  for (int k = 0; k < 100; ++k) torso.step(Eigen::Vector3d(std::nan(""), 0.0, 0.0), dt);
  EXPECT_TRUE(torso.velocity().allFinite());
  EXPECT_LT(torso.velocity().norm(), 1e-6);
  // The delay is clamped to the input history.
  JointResponseModel slow = JointResponseModel::second_order(1.0, 0.016, 0.3, 10.0);
  slow.step(Eigen::Vector3d::Ones(), dt);
  EXPECT_EQ(slow.delay_cycles(), JointResponseModel::kMaxInputs - 3);
  EXPECT_EQ(slow.delay_fraction_s(), 0.0);
}

TEST(JointResponseModel, EachNonFiniteComponentCountsAsZeroTheFiniteOnesAsTheyAre) {
  // The finiteness is checked on the sum first: finite components whose sum overflows are kept.
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::array<std::pair<Eigen::Vector3d, Eigen::Vector3d>, 5> cases{{
      {{0.1, -0.2, 0.3}, {0.1, -0.2, 0.3}},
      {{nan, -0.2, 0.3}, {0.0, -0.2, 0.3}},
      {{0.1, inf, -inf}, {0.1, 0.0, 0.0}},
      {{1e308, 1e308, 0.5}, {1e308, 1e308, 0.5}},
      {{-1e308, -1e308, nan}, {-1e308, -1e308, 0.0}},
  }};
  for (const auto& [u, counted] : cases) {
    JointResponseModel m = JointResponseModel::first_order(1.0, 0.05, 0.0);
    m.step(u, 0.01);
    m.step(Eigen::Vector3d::Zero(), 0.01);
    const Eigen::Vector3d& read = m.delayed_input(1);  // no delay: the previous cycle's input
    for (int i = 0; i < 3; ++i) EXPECT_EQ(read(i), counted(i)) << u.transpose();
  }
}

TEST(JointResponseModel, DisplacementIsTheExactIntegralOfTheVelocity) {
  const double dt = 0.01;
  const double D = 0.037;
  JointResponseModel model = JointResponseModel::second_order(0.978, 0.016, 0.286, D);
  model.set_input_age_cycles(1);  // as the neck's models run: the delay used is 27 ms
  ReferenceJoint ref = ReferenceJoint::second_order(0.978, 0.016, 0.286, D - dt, dt);
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d ref_position = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_prev = Eigen::Vector3d::Zero();
  double max_err = 0.0;
  for (int k = 0; k < 80; ++k) {
    const Eigen::Vector3d u = command_at(k);
    ref.inputs.push_back(u);
    model.step(u, dt);
    position += model.displacement();
    // The reference's velocity integrated (trapezoid at its 0.1 ms step) over [t_{k-1}, t_k].
    for (int j = 1; k > 0 && j <= 100; ++j) {
      const Eigen::Vector3d v = ref.velocity_at((k - 1) * dt + j * ReferenceJoint::kH);
      ref_position += 0.5 * (v_prev + v) * ReferenceJoint::kH;
      v_prev = v;
    }
    max_err = std::max(max_err, (position - ref_position).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(max_err, 1e-7);
  EXPECT_GT(ref_position.cwiseAbs().maxCoeff(), 0.05);
}

TEST(JointResponseModel, ReparametrizedItKeepsItsStateAndInputHistory) {
  const double dt = 0.01;
  JointResponseModel untouched = JointResponseModel::second_order(0.978, 0.016, 0.286, 0.037);
  JointResponseModel same = untouched;
  JointResponseModel adapted = JointResponseModel::second_order(1.27, 0.0208, 0.286, 0.047);
  JointResponseModel restarted = adapted;
  double max_same = 0.0, max_late = 0.0, first_after = 0.0;
  for (int k = 0; k < 100; ++k) {
    const Eigen::Vector3d u = command_at(k);
    if (k == 30) {
      same.set_second_order(0.978, 0.016, 0.286, 0.037);  // the same response: nothing changes
      adapted.set_second_order(0.978, 0.016, 0.286, 0.037);
      restarted = JointResponseModel::second_order(0.978, 0.016, 0.286, 0.037);
    }
    const Eigen::Vector3d y = untouched.step(u, dt);
    max_same = std::max(max_same, (same.step(u, dt) - y).cwiseAbs().maxCoeff());
    const Eigen::Vector3d y_adapted = adapted.step(u, dt);
    const Eigen::Vector3d y_restarted = restarted.step(u, dt);
    if (k == 30) first_after = (y_adapted - y_restarted).cwiseAbs().maxCoeff();
    if (k >= 70) max_late = std::max(max_late, (y_adapted - y).cwiseAbs().maxCoeff());
  }
  EXPECT_EQ(max_same, 0.0);
  // The commands in flight stay: a model rebuilt from scratch has lost them.
  EXPECT_GT(first_after, 0.05);
  // The old state decays with the new response (time constant Tw / zeta = 56 ms).
  EXPECT_LT(max_late, 1e-3);
}

/// E of the cascade z = y / (Tw^2 s^2 + 2 zeta Tw s + 1): z'' = wn^2 (y - z) - 2 zeta wn z'.
Eigen::Matrix2d cascade_input(const Eigen::Matrix2d& A) {
  Eigen::Matrix2d E = Eigen::Matrix2d::Zero();
  E(1, 0) = -A(1, 0);
  return E;
}

TEST(JointResponseSensitivity, TheCascadeIsTheBlockTriangularExponential) {
  for (const double Tw : {0.016, 0.008}) {
    for (const double zeta : {0.286, 0.7, 1.0, 2.0}) {
      for (const double T : {0.001, 0.0037, 0.01, 0.25}) {
        Eigen::Matrix2d A;
        Eigen::Vector2d B;
        lti::second_order(0.978, Tw, zeta, A, B);
        const Eigen::Matrix2d E = cascade_input(A);
        Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
        M.topLeftCorner<2, 2>() = A;
        M.bottomLeftCorner<2, 2>() = E;
        M.bottomRightCorner<2, 2>() = A;
        Eigen::Vector4d B4 = Eigen::Vector4d::Zero();
        B4.head<2>() = B;
        Eigen::Matrix4d Phi4;
        Eigen::Vector4d Gamma4;
        lti::zoh_discretize<4>(M, B4, T, Phi4, Gamma4);
        Eigen::Matrix2d Phi, L;
        Eigen::Vector2d Gamma, Lambda;
        lti::zoh_discretize_cascade(A, B, E, T, Phi, Gamma, L, Lambda);
        const auto rel = [](const auto& a, const auto& b) { return (a - b).norm() / b.norm(); };
        EXPECT_LT(rel(Phi, Phi4.topLeftCorner<2, 2>().eval()), 1e-12) << Tw << " " << zeta << " " << T;
        EXPECT_LT(rel(L, Phi4.bottomLeftCorner<2, 2>().eval()), 1e-12) << Tw << " " << zeta << " " << T;
        EXPECT_LT(rel(Gamma, Gamma4.head<2>().eval()), 1e-12);
        EXPECT_LT(rel(Lambda, Gamma4.tail<2>().eval()), 1e-12);
        EXPECT_EQ((Phi4.topRightCorner<2, 2>().norm()), 0.0);
      }
    }
  }
}

TEST(JointResponseSensitivity, TheCascadeGivesTheVelocitysDerivativesInZetaAndTw) {
  // dy/dzeta = -2 Tw z', dy/dTw = -2 Tw z'' - 2 zeta z', against central differences of models.
  const double K = 0.978, Tw = 0.016, zeta = 0.286, dt = 0.01, h = 1e-6;
  const auto model = [&](double period, double damping) {
    return JointResponseModel::second_order(K, period, damping, 0.0);
  };
  JointResponseModel y = model(Tw, zeta), z_plus = model(Tw, zeta + h), z_minus = model(Tw, zeta - h),
                     T_plus = model(Tw + h, zeta), T_minus = model(Tw - h, zeta);
  Eigen::Matrix2d A, Phi, L;
  Eigen::Vector2d B, Gamma, Lambda;
  lti::second_order(K, Tw, zeta, A, B);
  lti::zoh_discretize_cascade(A, B, cascade_input(A), dt, Phi, Gamma, L, Lambda);
  Eigen::Matrix<double, 2, 3> w = Eigen::Matrix<double, 2, 3>::Zero();
  double max_zeta_err = 0.0, max_Tw_err = 0.0, max_dzeta = 0.0, max_dTw = 0.0;
  for (int k = 0; k < 60; ++k) {
    const Eigen::Vector3d u = command_at(k);
    y.step(u, dt);
    for (JointResponseModel* m : {&z_plus, &z_minus, &T_plus, &T_minus}) m->step(u, dt);
    w = (Phi * w + L * y.state_before_step() + Lambda * y.delayed_input(1).transpose()).eval();
    const Eigen::Vector3d z = w.row(0).transpose(), z_rate = w.row(1).transpose();
    const Eigen::Vector3d z_accel = (y.velocity() - z) / (Tw * Tw) - 2.0 * zeta / Tw * z_rate;
    const Eigen::Vector3d d_zeta = (z_plus.velocity() - z_minus.velocity()) / (2.0 * h);
    const Eigen::Vector3d d_Tw = (T_plus.velocity() - T_minus.velocity()) / (2.0 * h);
    max_zeta_err = std::max(max_zeta_err, (d_zeta + 2.0 * Tw * z_rate).cwiseAbs().maxCoeff());
    max_Tw_err = std::max(max_Tw_err, (d_Tw + 2.0 * Tw * z_accel + 2.0 * zeta * z_rate).cwiseAbs().maxCoeff());
    max_dzeta = std::max(max_dzeta, d_zeta.cwiseAbs().maxCoeff());
    max_dTw = std::max(max_dTw, d_Tw.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(max_dzeta, 0.05);  // the commands excite both
  EXPECT_GT(max_dTw, 1.0);
  EXPECT_LT(max_zeta_err, 1e-6 * max_dzeta);
  EXPECT_LT(max_Tw_err, 1e-6 * max_dTw);
}

TEST(JointResponseSensitivity, TheDelaySensitivityHoldsAcrossAChangeOfTheDelay) {
  // A model re-discretized at a new delay (27 -> 31.4 ms, across a whole cycle; the two delays
  // read different inputs then, the two sides of the command's step at 25) keeps its state;
  // the derivative of its displacement in the delay against central differences of models at
  // D +- h that change alike, on every step. -(y_k - y_{k-1}), the shift of the integral's ends,
  // is that derivative only while the delay has not changed for a while.
  const double K = 0.978, Tw = 0.016, zeta = 0.286, dt = 0.01, h = 1e-6;
  const double D0 = 0.027, D1 = 0.0314;
  constexpr int kChange = 29;
  Eigen::Matrix2d A;
  Eigen::Vector2d B;
  lti::second_order(K, Tw, zeta, A, B);
  JointResponseModel m = JointResponseModel::second_order(K, Tw, zeta, D0);
  JointResponseModel m_plus = JointResponseModel::second_order(K, Tw, zeta, D0 + h);
  JointResponseModel m_minus = JointResponseModel::second_order(K, Tw, zeta, D0 - h);
  DelaySensitivity sensitivity;
  const auto discretize = [&] {
    Eigen::Matrix2d Phi, Phi_rest;
    Eigen::Vector2d Gamma;
    lti::zoh_discretize<2>(A, B, dt, Phi, Gamma);
    lti::zoh_discretize<2>(A, B, dt - m.delay_fraction_s(), Phi_rest, Gamma);
    sensitivity.discretize(A, B, Phi, Phi_rest);
  };
  double max_err = 0.0, max_shift_err = 0.0, max_d = 0.0;
  for (int k = 0; k < 80; ++k) {
    if (k == kChange) {
      m.set_second_order(K, Tw, zeta, D1);
      m_plus.set_second_order(K, Tw, zeta, D1 + h);
      m_minus.set_second_order(K, Tw, zeta, D1 - h);
    }
    const Eigen::Vector3d u = command_at(k);
    m.step(u, dt);
    m_plus.step(u, dt);
    m_minus.step(u, dt);
    if (k == 0 || k == kChange) discretize();
    const Eigen::Vector3d d = sensitivity.step(m);
    const Eigen::Vector3d d_ref = (m_plus.displacement() - m_minus.displacement()) / (2.0 * h);
    const Eigen::Vector3d shift = -(m.state().row(0) - m.state_before_step().row(0)).transpose();
    max_err = std::max(max_err, (d - d_ref).cwiseAbs().maxCoeff());
    if (k >= kChange) max_shift_err = std::max(max_shift_err, (shift - d_ref).cwiseAbs().maxCoeff());
    max_d = std::max(max_d, d_ref.cwiseAbs().maxCoeff());
  }
  EXPECT_EQ(m.delay_cycles(), 3);  // the change crossed a cycle: 2 + 7 ms -> 3 + 1.4 ms
  EXPECT_GT(max_d, 0.1);           // the commands excite it
  EXPECT_LT(max_err, 1e-6 * max_d);
  EXPECT_GT(max_shift_err, 0.05 * max_d);  // the case the shift gets wrong
}

/// Phi and Gamma from Eigen's matrix exponential of [[A, B], [0, 0]] T (Pade, unsupported module),
/// in long double and balanced (the state scaled by S = diag(1, wn): the companion form's wn^2
/// entry would otherwise ask for many more squarings), so that its own rounding stays below 1e-14.
void reference_zoh(const Eigen::Matrix2d& A, const Eigen::Vector2d& B, double T, Eigen::Matrix2d& Phi,
                   Eigen::Vector2d& Gamma) {
  using Matrix3l = Eigen::Matrix<long double, 3, 3>;
  const long double wn = A(1, 0) != 0.0 ? std::sqrt(static_cast<long double>(std::abs(A(1, 0)))) : 1.0L;
  Matrix3l S = Matrix3l::Identity();
  S(1, 1) = wn;
  Matrix3l M = Matrix3l::Zero();
  M.topLeftCorner<2, 2>() = A.cast<long double>() * static_cast<long double>(T);
  M.topRightCorner<2, 1>() = B.cast<long double>() * static_cast<long double>(T);
  const Matrix3l S_inv = S.inverse();
  const Matrix3l E = S * (S_inv * M * S).exp() * S_inv;
  Phi = E.topLeftCorner<2, 2>().cast<double>();
  Gamma = E.topRightCorner<2, 1>().cast<double>();
}

double relative(const auto& a, const auto& b) {
  return (a - b).norm() / std::max(b.norm(), std::numeric_limits<double>::min());
}

TEST(JointResponseDiscretization, TheClosedFormIsTheExponentialFromCriticalDampingToTinyAndLongPeriods) {
  int closed_forms = 0, cases = 0;
  for (const double Tw : {1e-4, 0.008, 0.016, 0.1}) {
    for (const double zeta : {1e-3, 0.286, 0.7, 1.0 - 1e-9, 1.0 - 1e-6, 1.0, 1.0 + 1e-6, 1.5, 5.0}) {
      for (const double T : {1e-9, 1e-6, 1e-4, 1e-3, 0.0037, 0.01, 0.1, 1.0}) {
        Eigen::Matrix2d A, Phi, Phi_ref, Phi_series;
        Eigen::Vector2d B, Gamma, Gamma_ref, Gamma_series;
        lti::second_order(0.978, Tw, zeta, A, B);
        lti::zoh_discretize_2x2(A, A.inverse(), B, T, Phi, Gamma);
        reference_zoh(A, B, T, Phi_ref, Gamma_ref);
        lti::zoh_discretize<2>(A, B, T, Phi_series, Gamma_series);
        const std::string at = "Tw " + std::to_string(Tw) + " zeta " + std::to_string(zeta) + " T " + std::to_string(T);
        if (T / Tw > 1e3) continue;  // beyond 160 periods the rounding of w T shows in the phase
        ++cases;
        EXPECT_LT(relative(Phi, Phi_ref), 1e-12) << at;
        EXPECT_LT(relative(Gamma, Gamma_ref), 1e-12) << at;
        if (T / (Tw * Tw) <= 300.0) {  // the series it replaces, where its few squarings do not show
          EXPECT_LT(relative(Phi, Phi_series), 1e-12) << at;
          EXPECT_LT(relative(Gamma, Gamma_series), 1e-12) << at;
        }
        if (T / Tw >= lti::kMinClosedFormArgument) ++closed_forms;
      }
    }
  }
  EXPECT_GT(2 * closed_forms, cases);  // most of the grid is the closed form's, not the series'
}

/// Phi, Gamma, L and Lambda of the cascade from Eigen's matrix exponential of
/// [[A, 0, B], [E, A, 0], [0, 0, 0]] T in long double, balanced as reference_zoh (both states
/// scaled by diag(1, wn)).
struct CascadeBlocks {
  Eigen::Matrix2d Phi, L;
  Eigen::Vector2d Gamma, Lambda;
};

CascadeBlocks reference_cascade(const Eigen::Matrix2d& A, const Eigen::Vector2d& B,
                                const Eigen::Matrix2d& E, double T) {
  using Matrix5l = Eigen::Matrix<long double, 5, 5>;
  const long double wn = std::sqrt(static_cast<long double>(std::abs(A(1, 0))));
  Matrix5l S = Matrix5l::Identity();
  S(1, 1) = S(3, 3) = wn;
  Matrix5l M = Matrix5l::Zero();
  const auto Tl = static_cast<long double>(T);
  M.block<2, 2>(0, 0) = A.cast<long double>() * Tl;
  M.block<2, 2>(2, 0) = E.cast<long double>() * Tl;
  M.block<2, 2>(2, 2) = A.cast<long double>() * Tl;
  M.block<2, 1>(0, 4) = B.cast<long double>() * Tl;
  const Matrix5l S_inv = S.inverse();
  const Matrix5l X = S * (S_inv * M * S).exp() * S_inv;
  return {X.block<2, 2>(0, 0).cast<double>(), X.block<2, 2>(2, 0).cast<double>(),
          X.block<2, 1>(0, 4).cast<double>(), X.block<2, 1>(2, 4).cast<double>()};
}

TEST(JointResponseDiscretization, TheCascadesClosedFormIsTheExponentialOverTheSameRanges) {
  // The cascade's own E (trace 0, dd from wn^2 alone) and a full one (dmu and every dd term).
  int closed_forms = 0, cases = 0;
  for (const double Tw : {1e-4, 0.008, 0.016, 0.1}) {
    for (const double zeta : {1e-3, 0.286, 0.7, 1.0 - 1e-9, 1.0 - 1e-6, 1.0, 1.0 + 1e-6, 1.5, 5.0}) {
      for (const double T : {1e-9, 1e-6, 1e-4, 1e-3, 0.0037, 0.01, 0.1, 1.0}) {
        if (T / Tw > 1e3) continue;  // as the 2 x 2's test: the rounding of w T in the phase
        Eigen::Matrix2d A;
        Eigen::Vector2d B;
        lti::second_order(0.978, Tw, zeta, A, B);
        const double wn = 1.0 / Tw;
        Eigen::Matrix2d E_full;
        E_full << 0.3 * wn, -0.2, 0.7 * wn * wn, -0.4 * wn;
        for (const Eigen::Matrix2d& E : {cascade_input(A), E_full}) {
          CascadeBlocks c;
          lti::zoh_discretize_cascade_2x2(A, A.inverse(), B, E, T, c.Phi, c.Gamma, c.L, c.Lambda);
          const CascadeBlocks ref = reference_cascade(A, B, E, T);
          const std::string at = "Tw " + std::to_string(Tw) + " zeta " + std::to_string(zeta) +
                                 " T " + std::to_string(T) + " E(0, 0) " + std::to_string(E(0, 0));
          ++cases;
          // Beyond 8 periods L's secular terms (T s, T c) carry the rounding of w T times w T.
          const double L_tolerance = T / Tw > 50.0 ? 1e-11 : 1e-12;
          EXPECT_LT(relative(c.Phi, ref.Phi), 1e-12) << at;
          EXPECT_LT(relative(c.Gamma, ref.Gamma), 1e-12) << at;
          EXPECT_LT(relative(c.L, ref.L), L_tolerance) << at;
          EXPECT_LT(relative(c.Lambda, ref.Lambda), 1e-12) << at;
          if (T / (Tw * Tw) <= 300.0) {  // the series it replaces, where its squarings do not show
            CascadeBlocks series;
            lti::zoh_discretize_cascade<2>(A, B, E, T, series.Phi, series.Gamma, series.L, series.Lambda);
            EXPECT_LT(relative(c.L, series.L), 1e-12) << at;
            EXPECT_LT(relative(c.Lambda, series.Lambda), 1e-12) << at;
          }
          if (T / Tw >= lti::kMinCascadeClosedFormArgument) ++closed_forms;
        }
      }
    }
  }
  EXPECT_GT(2 * closed_forms, cases);
}

TEST(JointResponseDiscretization, TheClosedFormOfAFirstOrderResponse) {
  for (const double tau : {1e-4, 0.05, 1.0}) {
    for (const double T : {1e-6, 0.001, 0.01, 0.1}) {
      Eigen::Matrix2d A, Phi, Phi_ref;
      Eigen::Vector2d B, Gamma, Gamma_ref;
      lti::first_order(1.0, tau, A, B);
      lti::zoh_discretize_2x2(A, A.inverse(), B, T, Phi, Gamma);
      reference_zoh(A, B, T, Phi_ref, Gamma_ref);
      EXPECT_LT(relative(Phi, Phi_ref), 1e-12) << tau << " " << T;
      EXPECT_LT(relative(Gamma, Gamma_ref), 1e-12) << tau << " " << T;
      EXPECT_NEAR(Gamma(0), -std::expm1(-T / tau), 1e-15);
    }
  }
}

}  // namespace
}  // namespace gazestab::est
