// The VO's constant-velocity prior: exact extrapolation of a constant twist, the prediction
// held after max_predict_s, and the jump gate (tight at frame rate, widening while lost).
#include <gtest/gtest.h>

#include <cmath>

#include "apace/vio/motion_prior.hpp"

namespace apace {
namespace {

Eigen::Isometry3d pose(const Eigen::Vector3d& p, double yaw, double pitch) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
  T.translation() = p;
  return T;
}

// A camera turning at a constant body rate and moving at a constant velocity.
Eigen::Isometry3d screw(double t) {
  Eigen::Isometry3d T = pose({1.0, -2.0, 1.5}, 0.3, 0.1);
  const Eigen::Vector3d w(0.2, -0.4, 1.1);
  T.linear() = T.linear() * Eigen::AngleAxisd(w.norm() * t, w.normalized()).toRotationMatrix();
  T.translation() += t * Eigen::Vector3d(2.0, -1.0, 0.3);
  return T;
}

TEST(MotionPrior, ExtrapolatesAConstantTwistExactly) {
  MotionPrior prior;
  prior.reset(screw(0.0), 0.0);
  prior.measured(screw(0.05), 0.05);
  ASSERT_TRUE(prior.has_velocity());
  const Eigen::Isometry3d P = prior.predict(0.15);
  EXPECT_LT((P.translation() - screw(0.15).translation()).norm(), 1e-12);
  EXPECT_LT((P.linear() - screw(0.15).linear()).norm(), 1e-12);
  EXPECT_TRUE(prior.consistent(screw(0.15), 0.15));
}

TEST(MotionPrior, HoldsWithoutVelocityAndAfterMaxPredict) {
  MotionPriorConfig c;
  c.max_predict_s = 0.5;
  MotionPrior prior(c);
  prior.reset(screw(0.0), 0.0);
  EXPECT_FALSE(prior.has_velocity());
  EXPECT_TRUE(prior.predict(1.0).isApprox(screw(0.0)));
  EXPECT_TRUE(prior.consistent(pose({50, 0, 0}, 0, 0), 0.05));  // nothing to gate against yet
  prior.measured(screw(0.05), 0.05);
  // Lost from t = 0.05: the prediction follows the twist to 0.55 s, then stays there.
  EXPECT_LT((prior.predict(0.55).translation() - screw(0.55).translation()).norm(), 1e-12);
  EXPECT_LT((prior.predict(3.0).translation() - screw(0.55).translation()).norm(), 1e-12);
  EXPECT_NEAR(prior.time_since_measured(0.55), 0.5, 1e-15);
}

TEST(MotionPrior, GateRejectsAFrameRateJumpAndWidensWhileLost) {
  const MotionPriorConfig c;
  MotionPrior prior(c);
  prior.reset(screw(0.0), 0.0);
  prior.measured(screw(0.05), 0.05);
  Eigen::Isometry3d jump = screw(0.10);
  jump.translation().x() += 0.6 * (c.gate_m + c.gate_growth_mps * 0.05);
  EXPECT_TRUE(prior.consistent(jump, 0.10));
  jump.translation().x() += 0.8 * (c.gate_m + c.gate_growth_mps * 0.05);
  EXPECT_FALSE(prior.consistent(jump, 0.10));  // the grid-aliasing case: a step the motion cannot explain
  EXPECT_TRUE(prior.consistent(jump, 0.60));   // the same offset after half a second lost
  Eigen::Isometry3d turn = screw(0.10);
  const double gate_rad = (c.gate_deg + c.gate_growth_dps * 0.05) * 3.14159265358979 / 180.0;
  turn.linear() = turn.linear() * Eigen::AngleAxisd(1.2 * gate_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_FALSE(prior.consistent(turn, 0.10));
  turn = screw(0.10);
  turn.linear() = turn.linear() * Eigen::AngleAxisd(0.8 * gate_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_TRUE(prior.consistent(turn, 0.10));
}

// Lost from 0.05 s, the map rebuilt at each frame's prediction: the prediction keeps the
// twist up to max_predict_s after the last measurement, and the first measurement after the
// loss takes its velocity against the last anchor (one frame), not across the whole gap.
// A correction's gate is on the pose it moves (camera centre and rotation), not on the
// correction's transform: a 1 deg turn of a keyframe 9 m from the map's origin moves that
// transform's translation by 16 cm, the keyframe not at all.
TEST(MotionPrior, TheFrameGateMeasuresTheCorrectedPoseNotTheOrigin) {
  const MotionPrior prior;  // gate 0.1 m, 3 deg
  const Eigen::Isometry3d before = pose({-9.0, 0.5, 1.3}, 0.2, 0.0);
  Eigen::Isometry3d turned = before;
  turned.linear() = before.linear() * Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_GT((turned * before.inverse()).translation().norm(), 0.15);
  EXPECT_TRUE(prior.within_frame_gate(before, turned));
  Eigen::Isometry3d moved = before;
  moved.translation() += Eigen::Vector3d(0.0, 0.09, 0.0);
  EXPECT_TRUE(prior.within_frame_gate(before, moved));
  moved.translation() += Eigen::Vector3d(0.0, 0.02, 0.0);
  EXPECT_FALSE(prior.within_frame_gate(before, moved));
  turned.linear() = before.linear() * Eigen::AngleAxisd(3.2 * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_FALSE(prior.within_frame_gate(before, turned));
}

TEST(MotionPrior, AnAnchoredLossKeepsTheTwistAndMeasuresFromTheAnchor) {
  MotionPriorConfig c;
  c.max_predict_s = 0.5;
  MotionPrior prior(c);
  prior.reset(screw(0.0), 0.0);
  prior.measured(screw(0.05), 0.05);
  for (int k = 2; k <= 8; ++k) {
    const double t = 0.05 * k;
    const Eigen::Isometry3d P = prior.predict(t);
    EXPECT_LT((P.translation() - screw(t).translation()).norm(), 1e-9) << t;
    prior.anchored(P, t);
  }
  // The camera stopped at 0.40 s: measured there twice; the velocity follows within a frame.
  prior.measured(screw(0.40), 0.45);
  EXPECT_LT(prior.velocity_world().norm(), 1e-9);
  // The horizon: anchored past max_predict_s after the last measurement, the prediction holds.
  MotionPrior lost(c);
  lost.reset(screw(0.0), 0.0);
  lost.measured(screw(0.05), 0.05);
  lost.anchored(lost.predict(0.5), 0.5);
  EXPECT_LT((lost.predict(0.9).translation() - screw(0.55).translation()).norm(), 1e-9);
}

}  // namespace
}  // namespace apace
