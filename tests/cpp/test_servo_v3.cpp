// The v3 servos: high-gain motors capped at each joint's effort and speed (the URDF's
// <limit effort velocity>), with held joints welded while their weld's torque is within
// the joint's effort (effort_weld "within_effort") or never ("never": the exact capped
// solution the welds are measured against).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "hoap1_fixture.hpp"

using namespace evohum;
using fixture::hoap1;

namespace {

PhysicsParams v3(EffortWeld weld) {
  PhysicsParams p;
  p.servo = Servo::HighGain;
  p.stepper = Stepper::Dantzig;
  p.dt = 0.001;
  p.high_gain_effort_limit = true;
  p.high_gain_velocity_limit = true;
  p.effort_weld = weld;
  p.mu = hoap1().mu;
  return p;
}

int joint(const std::string& name) { return hoap1().model.joint_index(name); }

EpisodeSettings record_all(const Simulator& sim) {
  EpisodeSettings s;
  s.points = hoap1().points;
  s.record_every = 1;
  (void)sim;
  return s;
}

// steps x 20 references: standby, with f(i, q) changing row i.
template <class F>
std::vector<double> references(int64_t steps, const std::vector<double>& start, F f) {
  std::vector<double> refs;
  for (int64_t i = 0; i < steps; ++i) {
    std::vector<double> q = start;
    f(i, q);
    for (int j = 0; j < 20; ++j) {
      const auto& spec = hoap1().model.joints()[static_cast<size_t>(j)];
      q[static_cast<size_t>(j)] = std::min(std::max(q[static_cast<size_t>(j)], spec.lower), spec.upper);
    }
    refs.insert(refs.end(), q.begin(), q.end());
  }
  return refs;
}

// Every joint steps by up to `jump` rad towards the middle of its range at step 50 and
// holds (at most 80 % of the way to the middle: a joint driven into its range stop is
// held by the stop, whose force has no limit, docs/physics.md).
std::vector<double> jumps(int64_t steps, const std::vector<double>& start, double jump) {
  return references(steps, start, [&](int64_t i, std::vector<double>& q) {
    if (i < 50) return;
    for (int j = 0; j < 20; ++j) {
      const auto& spec = hoap1().model.joints()[static_cast<size_t>(j)];
      const double to_middle = 0.5 * (spec.lower + spec.upper) - start[static_cast<size_t>(j)];
      q[static_cast<size_t>(j)] += std::copysign(std::min(jump, 0.8 * std::fabs(to_middle)), to_middle);
    }
  });
}

// 0 -> 1 -> 0 over [a, b) steps with no jump in speed (1 - cos), 0 outside.
double bump(int64_t i, int64_t a, int64_t b) {
  if (i < a || i >= b) return 0.0;
  return 0.5 * (1 - std::cos(2 * M_PI * static_cast<double>(i - a) / static_cast<double>(b - a)));
}

void expect_within_efforts(const EpisodeResult& r, const char* what) {
  for (int j = 0; j < 20; ++j) {
    const double effort = hoap1().model.joints()[static_cast<size_t>(j)].effort;
    EXPECT_LE(r.peak_torque[static_cast<size_t>(j)], effort * (1 + 1e-9)) << what << ": joint " << j;
    EXPECT_EQ(r.over_effort_steps[static_cast<size_t>(j)], 0) << what << ": joint " << j;
    for (int f = 0; f < r.recording.frames; ++f)
      ASSERT_LE(std::fabs(r.recording.torque[static_cast<size_t>(f * 20 + j)]), effort * (1 + 1e-9))
          << what << ": joint " << j << " at frame " << f;
  }
}

// The arm's weight times its lever at the right shoulder pitch, arm forward and horizontal.
double arm_moment(const std::vector<double>& pose, double g) {
  const auto& model = hoap1().model;
  const int arm_link = model.joints()[static_cast<size_t>(joint("right_shoulder_pitch"))].child;
  const auto frames = model.forward_kinematics(Eigen::Isometry3d::Identity(), pose);
  const Eigen::Vector3d shoulder = frames[static_cast<size_t>(arm_link)].translation();
  double moment = 0.0;
  for (size_t l = 0; l < model.links().size(); ++l) {
    bool beyond = false;
    for (int a = static_cast<int>(l); a > 0;
         a = model.joints()[static_cast<size_t>(model.links()[static_cast<size_t>(a)].parent_joint)].parent)
      if (a == arm_link) beyond = true;
    if (beyond) moment += model.links()[l].mass * g * ((frames[l] * model.links()[l].com).x() - shoulder.x());
  }
  return moment;
}

// The packaged HOAP-1 with the right shoulder pitch's effort set to `effort`.
RobotModel with_shoulder_effort(double effort) {
  std::ifstream file(std::string(EVOHUM_MODELS_DIR) + "/hoap1.urdf");
  std::stringstream text;
  text << file.rdbuf();
  std::string urdf = text.str();
  const size_t at = urdf.find("<joint name=\"right_shoulder_pitch\"");
  const size_t e = urdf.find("effort=\"", at) + 8;
  urdf.replace(e, urdf.find('"', e) - e, std::to_string(effort));
  std::vector<std::string> order;
  for (int j = 0; j < 20; ++j) order.push_back(hoap1().model.joints()[static_cast<size_t>(j)].name);
  return RobotModel::from_urdf_string(urdf, order);
}

}  // namespace

TEST(ServoV3, EffortWeldNamesRoundTripAndUnknownOnesAreRejected) {
  EXPECT_EQ(effort_weld_from_name("never"), EffortWeld::Never);
  EXPECT_EQ(effort_weld_from_name("within_effort"), EffortWeld::WithinEffort);
  EXPECT_EQ(effort_weld_name(EffortWeld::WithinEffort), "within_effort");
  EXPECT_THROW(effort_weld_from_name("always"), std::invalid_argument);
  // A world with welds and capped motors needs within_effort; v2's welded world is unchanged.
  EXPECT_THROW(World(hoap1().model, v3(EffortWeld::Never), hoap1().kp, hoap1().kd, std::vector<char>(20, 1),
                     hoap1().standby),
               std::invalid_argument);
  EXPECT_NO_THROW(World(hoap1().model, v3(EffortWeld::WithinEffort), hoap1().kp, hoap1().kd,
                        std::vector<char>(20, 1), hoap1().standby));
  EXPECT_TRUE(v3(EffortWeld::WithinEffort).welds_within_effort());
  EXPECT_FALSE(v3(EffortWeld::WithinEffort).welds_held_joints());
  EXPECT_FALSE(v3(EffortWeld::Never).welds_within_effort());
}

TEST(ServoV3, NoJointExceedsItsEffortOnTheFloor) {
  for (EffortWeld weld : {EffortWeld::Never, EffortWeld::WithinEffort}) {
    const Simulator sim(hoap1().model, v3(weld), hoap1().kp, hoap1().kd, hoap1().standby, 0.5, 0);
    const auto refs = jumps(600, hoap1().standby, 0.6);  // every joint at once: the robot falls
    const auto r = sim.run_reference(refs.data(), 600, record_all(sim));
    ASSERT_FALSE(r.unstable) << r.unstable_reason;
    expect_within_efforts(r, weld == EffortWeld::Never ? "never" : "within_effort");
    // Something saturated: the test asks for more than the motors have.
    double top = 0.0;
    for (int j = 0; j < 20; ++j)
      top = std::max(top, r.peak_torque[static_cast<size_t>(j)] / hoap1().model.joints()[static_cast<size_t>(j)].effort);
    EXPECT_GT(top, 0.999);
  }
}

TEST(ServoV3, NoJointExceedsItsEffortInTheAir) {
  for (EffortWeld weld : {EffortWeld::Never, EffortWeld::WithinEffort}) {
    // Dropped from 2 m without settling: 0.4 s of free fall, every joint jumping.
    const Simulator sim(hoap1().model, v3(weld), hoap1().kp, hoap1().kd, hoap1().standby, 0.0, 0, 2.0);
    const auto refs = jumps(400, hoap1().standby, 0.6);
    const auto r = sim.run_reference(refs.data(), 400, record_all(sim));
    ASSERT_FALSE(r.unstable) << r.unstable_reason;
    ASSERT_GT(r.final_points[2], 0.5) << "still in the air";
    expect_within_efforts(r, weld == EffortWeld::Never ? "never" : "within_effort");
  }
}

TEST(ServoV3, AWeldWithinEffortMovesAsTheCappedMotorWhenNothingSaturates) {
  // Standing, the knees bend slowly and return, an arm swings slowly: no joint nears its
  // effort, so welding the held joints is the same mechanics as capped motors.
  const auto refs = references(3000, hoap1().standby, [](int64_t i, std::vector<double>& q) {
    const double s = bump(i, 0, 1000);
    for (const char* n : {"right_knee", "left_knee"}) q[static_cast<size_t>(joint(n))] += 0.2 * s;
    for (const char* n : {"right_hip_pitch", "left_hip_pitch"}) q[static_cast<size_t>(joint(n))] -= 0.1 * s;
    for (const char* n : {"right_ankle_pitch", "left_ankle_pitch"}) q[static_cast<size_t>(joint(n))] -= 0.1 * s;
    q[static_cast<size_t>(joint("right_shoulder_pitch"))] -= 0.5 * bump(i, 1500, 2500);
  });
  EpisodeResult r[2];
  int k = 0;
  for (EffortWeld weld : {EffortWeld::Never, EffortWeld::WithinEffort}) {
    const Simulator sim(hoap1().model, v3(weld), hoap1().kp, hoap1().kd, hoap1().standby, 0.5, 0);
    EpisodeSettings s;
    s.points = hoap1().points;
    r[k++] = sim.run_reference(refs.data(), 3000, s);
  }
  ASSERT_FALSE(r[0].unstable || r[1].unstable);
  EXPECT_EQ(r[1].weld_releases, 0);
  EXPECT_GT(r[1].rebuilds, 0);
  for (int j = 0; j < 20; ++j) EXPECT_LT(r[0].peak_torque[static_cast<size_t>(j)], 0.9 * hoap1().model.joints()[static_cast<size_t>(j)].effort) << j;
  for (size_t i = 0; i < r[0].final_points.size(); ++i) EXPECT_NEAR(r[0].final_points[i], r[1].final_points[i], 1e-5) << i;
  for (int j = 0; j < 20; ++j) EXPECT_NEAR(r[0].final_q[static_cast<size_t>(j)], r[1].final_q[static_cast<size_t>(j)], 1e-5) << j;
}

TEST(ServoV3, ASaturatedJointLagsThenRecoversAndIsWeldedAgain) {
  // The right arm's reference jumps from hanging to forward in one step: the motor
  // can turn it at 5 rad/s at most, with 3 N m at most, so it lags, then reaches the
  // reference and holds it (welded again under within_effort).
  const int sp = joint("right_shoulder_pitch");
  const double start = hoap1().standby[static_cast<size_t>(sp)];
  const auto refs = references(1500, hoap1().standby, [&](int64_t i, std::vector<double>& q) {
    if (i >= 100) q[static_cast<size_t>(sp)] = start - 1.5;
  });
  EpisodeResult r[2];
  int k = 0;
  for (EffortWeld weld : {EffortWeld::Never, EffortWeld::WithinEffort}) {
    const Simulator sim(hoap1().model, v3(weld), hoap1().kp, hoap1().kd, hoap1().standby, 0.5, 0);
    r[k++] = sim.run_reference(refs.data(), 1500, record_all(sim));
  }
  for (const auto& e : r) {
    ASSERT_FALSE(e.unstable) << e.unstable_reason;
    const auto q_at = [&](int frame) { return e.recording.q[static_cast<size_t>(frame * 20 + sp)]; };
    // 50 ms after the jump the arm has turned at most 5 rad/s x 50 ms.
    EXPECT_GT(std::fabs(q_at(150) - (start - 1.5)), 1.5 - 5.0 * 0.051);
    EXPECT_LE(std::fabs(q_at(150) - start), 5.0 * 0.051);
    // It saturated its effort on the way (the first steps accelerate the arm).
    EXPECT_GT(e.peak_torque[static_cast<size_t>(sp)], 0.999 * hoap1().model.joints()[static_cast<size_t>(sp)].effort);
    // Recovered: at its reference from half a second on.
    EXPECT_NEAR(q_at(1000), start - 1.5, 1e-6);
    EXPECT_NEAR(q_at(1499), start - 1.5, 1e-6);
  }
  // Welded again: the world was rebuilt after the motion (the arm welded once still).
  EXPECT_GE(r[1].rebuilds, 2);
  for (size_t i = 0; i < r[0].final_points.size(); ++i) EXPECT_NEAR(r[0].final_points[i], r[1].final_points[i], 1e-4) << i;
}

TEST(ServoV3, AHorizontalArmThatNeedsMoreThanItsShouldersEffortSagsOneThatNeedsLessHolds) {
  std::vector<double> pose = hoap1().standby;
  for (const char* name : {"right_shoulder_pitch", "right_elbow", "right_shoulder_roll", "right_upper_arm_yaw"})
    pose[static_cast<size_t>(joint(name))] = 0.0;
  const double moment = arm_moment(pose, 9.81);
  ASSERT_GT(moment, 0.1);
  const int sp = joint("right_shoulder_pitch");
  for (double factor : {0.5, 2.0}) {
    const RobotModel model = with_shoulder_effort(factor * moment);
    for (EffortWeld weld : {EffortWeld::Never, EffortWeld::WithinEffort}) {
      PhysicsParams p = v3(weld);
      const Simulator sim(model, p, hoap1().kp, hoap1().kd, pose, 0.5, 0);
      const auto refs = references(1000, pose, [](int64_t, std::vector<double>&) {});
      const auto r = sim.run_reference(refs.data(), 1000, record_all(sim));
      ASSERT_FALSE(r.unstable) << r.unstable_reason;
      const double sag = r.final_q[static_cast<size_t>(sp)] - pose[static_cast<size_t>(sp)];  // + is down
      EXPECT_LE(r.peak_torque[static_cast<size_t>(sp)], factor * moment * (1 + 1e-9));
      if (factor < 1) {
        EXPECT_GT(sag, 0.5) << "an arm needing twice its shoulder's effort sags";
      } else {
        EXPECT_LT(std::fabs(sag), 1e-6) << "an arm needing half its shoulder's effort holds";
        // Welded, the shoulder's torque is the subtree balance's: m g r (as uncapped v2).
        if (weld == EffortWeld::WithinEffort)
          EXPECT_NEAR(std::fabs(r.recording.torque[static_cast<size_t>((r.recording.frames - 1) * 20 + sp)]), moment,
                    0.02 * moment);
        if (weld == EffortWeld::WithinEffort) EXPECT_EQ(r.weld_releases, 0);
      }
    }
  }
}

TEST(ServoV3, TheSameEpisodeTwiceGivesIdenticalBitsTheSecondFromTheFirstsStoredState) {
  const Simulator sim(hoap1().model, v3(EffortWeld::WithinEffort), hoap1().kp, hoap1().kd, hoap1().standby, 0.5, 0);
  const int sp = joint("right_shoulder_pitch");
  const auto refs = references(800, hoap1().standby, [&](int64_t i, std::vector<double>& q) {
    if (i >= 100) q[static_cast<size_t>(sp)] -= 1.5;
    if (i >= 300) q[static_cast<size_t>(joint("left_knee"))] += 0.3;
  });
  EpisodeSettings s;
  s.points = hoap1().points;
  const auto a = sim.run_reference(refs.data(), 800, s);
  const auto b = sim.run_reference(refs.data(), 800, s);
  EXPECT_EQ(0, std::memcmp(a.final_links.data(), b.final_links.data(), a.final_links.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(a.peak_torque.data(), b.peak_torque.data(), a.peak_torque.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(a.final_q.data(), b.final_q.data(), a.final_q.size() * sizeof(double)));
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.weld_releases, b.weld_releases);
  // The second episode starts from a state the first stored at one of its rebuilds.
  EXPECT_EQ(sim.prefix_cache_stats().episodes, 2);
  EXPECT_EQ(sim.prefix_cache_stats().resumed, 1);
  EXPECT_GT(sim.prefix_cache_stats().steps_skipped, 0);
  Simulator uncached(hoap1().model, v3(EffortWeld::WithinEffort), hoap1().kp, hoap1().kd, hoap1().standby, 0.5,
                     0);
  uncached.set_prefix_cache_capacity(0);
  const auto c = uncached.run_reference(refs.data(), 800, s);
  EXPECT_EQ(0, std::memcmp(a.final_links.data(), c.final_links.data(), a.final_links.size() * sizeof(double)));
}

TEST(ServoV3, TheVelocityLimitCapsTheMotorsSpeed) {
  // Unwelded capped motors without the speed cap turn the arm faster than 5 rad/s.
  const int sp = joint("right_shoulder_pitch");
  const double start = hoap1().standby[static_cast<size_t>(sp)];
  const auto refs = references(300, hoap1().standby, [&](int64_t i, std::vector<double>& q) {
    if (i >= 100) q[static_cast<size_t>(sp)] = start - 1.5;
  });
  double turned[2];
  int k = 0;
  for (bool cap : {false, true}) {
    PhysicsParams p = v3(EffortWeld::Never);
    p.high_gain_velocity_limit = cap;
    const Simulator sim(hoap1().model, p, hoap1().kp, hoap1().kd, hoap1().standby, 0.5, 0);
    const auto r = sim.run_reference(refs.data(), 300, record_all(sim));
    ASSERT_FALSE(r.unstable);
    double fastest = 0.0;
    for (int f = 101; f < r.recording.frames; ++f)
      fastest = std::max(fastest, std::fabs(r.recording.q[static_cast<size_t>(f * 20 + sp)] -
                                            r.recording.q[static_cast<size_t>((f - 1) * 20 + sp)]) / p.dt);
    turned[k++] = fastest;
  }
  EXPECT_GT(turned[0], 6.0);
  EXPECT_LE(turned[1], 5.0 * (1 + 1e-6));
}
