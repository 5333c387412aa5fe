// The high-gain servo mode (OpenHRP's HIGH_GAIN_MODE): exact tracking, free-body
// mechanics with prescribed joints, torques read back, welding held joints.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "hoap1_fixture.hpp"

using namespace evohum;
using fixture::Hoap1;
using fixture::hoap1;

namespace {

PhysicsParams high_gain(double dt, bool weld = true) {
  PhysicsParams p;
  p.servo = Servo::HighGain;
  p.stepper = Stepper::Dantzig;
  p.dt = dt;
  p.weld_held_joints = weld;
  return p;
}

int joint(const std::string& name) { return hoap1().model.joint_index(name); }

EpisodeSettings feet_only(const Simulator& sim) {
  EpisodeSettings s;
  s.points = hoap1().points;
  for (const auto& n : sim.geom_names()) s.fall_geoms.push_back(n.rfind("right_foot/", 0) != 0 && n.rfind("left_foot/", 0) != 0);
  s.record_every = 1;
  return s;
}

// Every joint ramps at the paper's 0.27 rad/s towards the middle of its range for
// ramp_s, then holds: refs (steps x 20).
std::vector<double> all_joints_ramp(const Simulator& sim, double ramp_s, double hold_s, double speed = 0.27) {
  const double dt = sim.physics().dt;
  const auto ramp = static_cast<int64_t>(std::llround(ramp_s / dt));
  const auto steps = ramp + static_cast<int64_t>(std::llround(hold_s / dt));
  std::vector<double> refs;
  for (int64_t i = 0; i < steps; ++i)
    for (int j = 0; j < 20; ++j) {
      const auto& spec = hoap1().model.joints()[static_cast<size_t>(j)];
      const double start = hoap1().standby[static_cast<size_t>(j)];
      const double direction = start < 0.5 * (spec.lower + spec.upper) ? 1.0 : -1.0;
      refs.push_back(start + direction * speed * dt * static_cast<double>(std::min(i, ramp)));
    }
  return refs;
}

// Largest |q - q_ref| over every recorded step: frame f is the state at time f dt,
// which the high-gain joints reach exactly (row f of the references).
double worst_tracking_error(const EpisodeResult& r, const std::vector<double>& refs) {
  double worst = 0.0;
  const int n = std::min(r.recording.frames, static_cast<int>(refs.size() / 20));
  for (int f = 1; f < n; ++f)
    for (int j = 0; j < 20; ++j)
      worst = std::max(worst, std::fabs(r.recording.q[static_cast<size_t>(f * 20 + j)] - refs[static_cast<size_t>(f * 20 + j)]));
  return worst;
}

}  // namespace

TEST(HighGain, UnknownServoAndStepperNamesAreRejected) {
  EXPECT_EQ(servo_from_name("high_gain"), Servo::HighGain);
  EXPECT_EQ(servo_name(servo_from_name("pd")), "pd");
  EXPECT_THROW(servo_from_name("highgain"), std::invalid_argument);
  EXPECT_THROW(stepper_from_name("quick"), std::invalid_argument);
}

TEST(HighGain, EveryJointTracksItsReferenceStandingOnTheFloor) {
  for (double dt : {0.001, 0.005}) {
    const Simulator sim = fixture::make_simulator(hoap1(), high_gain(dt));
    const auto refs = all_joints_ramp(sim, 0.3, 0.5);
    const int64_t steps = static_cast<int64_t>(refs.size() / 20);
    const auto r = sim.run_reference(refs.data(), steps, feet_only(sim));
    ASSERT_FALSE(r.unstable) << r.unstable_reason;
    EXPECT_EQ(r.steps, steps);
    EXPECT_LT(worst_tracking_error(r, refs), 1e-4) << "dt " << dt;
  }
}

TEST(HighGain, EveryJointTracksItsReferenceInTheAir) {
  PhysicsParams weightless = high_gain(0.005);
  weightless.gravity = 0.0;
  const Simulator sim = fixture::make_simulator(hoap1(), weightless, 0.0);  // floating 1 mm up
  const auto refs = all_joints_ramp(sim, 0.5, 0.2);
  const auto r = sim.run_reference(refs.data(), static_cast<int64_t>(refs.size() / 20), feet_only(sim));
  ASSERT_FALSE(r.unstable) << r.unstable_reason;
  EXPECT_LT(worst_tracking_error(r, refs), 1e-4);
}

namespace {

// Centre of mass (m) and angular momentum about it (kg m^2/s) of a world's links.
void com_and_momentum(const World& world, const RobotModel& model, Eigen::Vector3d& com, Eigen::Vector3d& vcom,
                      Eigen::Vector3d& h) {
  const auto states = world.body_states();
  double m = 0;
  com.setZero();
  vcom.setZero();
  for (size_t l = 0; l < states.size(); ++l) {
    const double ml = model.links()[l].mass;
    m += ml;
    com += ml * Eigen::Vector3d(states[l][0], states[l][1], states[l][2]);
    vcom += ml * Eigen::Vector3d(states[l][7], states[l][8], states[l][9]);
  }
  com /= m;
  vcom /= m;
  h.setZero();
  for (size_t l = 0; l < states.size(); ++l) {
    const auto& s = states[l];
    const Eigen::Vector3d x(s[0], s[1], s[2]), v(s[7], s[8], s[9]), w(s[10], s[11], s[12]);
    const Eigen::Matrix3d R = Eigen::Quaterniond(s[3], s[4], s[5], s[6]).normalized().toRotationMatrix();
    const Eigen::Matrix3d I = R * model.links()[l].inertia * R.transpose();
    h += model.links()[l].mass * (x - com).cross(v - vcom) + I * w;
  }
}

}  // namespace

TEST(HighGain, ARobotInTheAirMovingItsJointsKeepsItsBallisticCentreOfMassAndItsSpin) {
  // Thrown up from 2 m with no floor in reach for 0.3 s, the robot swings arms and legs.
  // The joints only exchange internal forces: the centre of mass follows the parabola,
  // and the angular momentum about it stays what it was.
  const double dt = 0.001;
  PhysicsParams p = high_gain(dt, /*weld=*/false);
  const auto& model = hoap1().model;
  World world(model, p, hoap1().kp, hoap1().kd);
  Eigen::Isometry3d root = Eigen::Isometry3d::Identity();
  root.translation().z() = 2.0;
  world.set_kinematic_pose(root, hoap1().standby);
  auto states = world.body_states();
  const Eigen::Vector3d v0(0.3, -0.1, 1.0), w0(0.0, 0.5, 0.2);  // a throw with some spin
  for (auto& s : states) {
    const Eigen::Vector3d v = v0 + w0.cross(Eigen::Vector3d(s[0], s[1], s[2]) - Eigen::Vector3d(0, 0, 2.2));
    s[7] = v.x(); s[8] = v.y(); s[9] = v.z();
    s[10] = w0.x(); s[11] = w0.y(); s[12] = w0.z();
  }
  world.set_body_states(states);
  Eigen::Vector3d c0, vc0, h0;
  com_and_momentum(world, model, c0, vc0, h0);
  const auto refs = [&] {
    std::vector<double> q(hoap1().standby);
    return q;
  }();
  std::vector<double> q = refs;
  const int steps = 300;
  for (int i = 1; i <= steps; ++i) {
    const double t = i * dt;
    for (const char* name : {"right_shoulder_pitch", "left_shoulder_pitch"}) q[static_cast<size_t>(joint(name))] = refs[static_cast<size_t>(joint(name))] - 2.0 * t;
    for (const char* name : {"right_hip_pitch", "left_knee"}) q[static_cast<size_t>(joint(name))] = refs[static_cast<size_t>(joint(name))] + 1.5 * t * (name[0] == 'r' ? -1 : 1);
    world.step(q.data());
  }
  Eigen::Vector3d c, vc, h;
  com_and_momentum(world, model, c, vc, h);
  const double T = steps * dt, g = p.gravity;
  // Semi-implicit Euler on the centre of mass: z drops by g dt^2 n (n + 1) / 2.
  const Eigen::Vector3d expected = c0 + vc0 * T + Eigen::Vector3d(0, 0, -g * dt * dt * steps * (steps + 1) / 2.0);
  EXPECT_LT((c - expected).norm(), 1e-4) << "centre of mass off the parabola by " << (c - expected).norm() << " m";
  EXPECT_LT((vc - (vc0 + Eigen::Vector3d(0, 0, -g * T))).norm(), 1e-4);
  EXPECT_LT((h - h0).norm(), 2e-3 * std::max(1.0, h0.norm())) << "angular momentum drifted from " << h0.transpose()
                                                                 << " to " << h.transpose();
}

TEST(HighGain, AHorizontalStraightArmHoldsItsWeightTimesItsLeverAtTheShoulder) {
  // Arms forward and horizontal (shoulder pitch 0), elbows straight, standing still:
  // the shoulder pitch torque is m g r, with r the arm's centre-of-mass lever.
  std::vector<double> pose = hoap1().standby;
  for (const char* name : {"right_shoulder_pitch", "left_shoulder_pitch", "right_elbow", "left_elbow",
                           "right_shoulder_roll", "left_shoulder_roll", "right_upper_arm_yaw", "left_upper_arm_yaw"})
    pose[static_cast<size_t>(joint(name))] = 0.0;
  PhysicsParams p = high_gain(0.005);
  p.mu = hoap1().mu;
  const Simulator sim(hoap1().model, p, hoap1().kp, hoap1().kd, pose, 1.0, 0);
  // The shoulder is driven (a tiny ramp that returns), so it is a hinge read back by
  // joint feedback; the rest of the arm is welded and read back by Newton-Euler.
  std::vector<double> refs;
  const int steps = 400;
  const int sp = joint("right_shoulder_pitch");
  for (int i = 0; i < steps; ++i) {
    std::vector<double> q = pose;
    q[static_cast<size_t>(sp)] = i < 20 ? -1e-4 * i : (i < 40 ? -1e-4 * (40 - i) : 0.0);
    refs.insert(refs.end(), q.begin(), q.end());
  }
  auto settings = feet_only(sim);
  const auto r = sim.run_reference(refs.data(), steps, settings);
  ASSERT_FALSE(r.fell || r.unstable) << r.unstable_reason;
  // Expected: about the shoulder axis (y), gravity on the arm links beyond it.
  const auto& model = hoap1().model;
  const int arm_link = model.joints()[static_cast<size_t>(sp)].child;
  const auto frames = model.forward_kinematics(Eigen::Isometry3d::Identity(), pose);
  const Eigen::Vector3d shoulder = frames[static_cast<size_t>(arm_link)].translation();
  double moment = 0.0;
  for (size_t l = 0; l < model.links().size(); ++l) {
    int a = static_cast<int>(l);
    bool beyond = false;
    while (a > 0) {
      if (a == arm_link) beyond = true;
      a = model.joints()[static_cast<size_t>(model.links()[static_cast<size_t>(a)].parent_joint)].parent;
    }
    if (!beyond) continue;
    const Eigen::Vector3d x = frames[l] * model.links()[l].com;
    moment += model.links()[l].mass * p.gravity * (x.x() - shoulder.x());  // lever forward of the shoulder
  }
  ASSERT_GT(moment, 0.1);
  const double tau = r.recording.torque[static_cast<size_t>((r.recording.frames - 1) * 20 + sp)];
  // The hinge torque on the arm holds it up against gravity: |tau| = m g r.
  EXPECT_NEAR(std::fabs(tau), moment, 0.02 * moment) << "tau " << tau << " N m, m g r " << moment << " N m";
  // The welded elbow carries the forearm: its Newton-Euler torque is its own m g r.
  const int el = joint("right_elbow");
  const int forearm = model.joints()[static_cast<size_t>(el)].child;
  const Eigen::Vector3d elbow = frames[static_cast<size_t>(forearm)].translation();
  const double elbow_moment = model.links()[static_cast<size_t>(forearm)].mass * p.gravity *
                              ((frames[static_cast<size_t>(forearm)] * model.links()[static_cast<size_t>(forearm)].com).x() - elbow.x());
  const double tau_elbow = r.recording.torque[static_cast<size_t>((r.recording.frames - 1) * 20 + el)];
  EXPECT_NEAR(std::fabs(tau_elbow), elbow_moment, 0.02 * elbow_moment);
}

TEST(HighGain, FeedbackAndNewtonEulerGiveTheSameTorquesForDrivenJoints) {
  // Two independent read-backs of one step: ODE's joint feedback and the subtree balance.
  const double dt = 0.005;
  PhysicsParams p = high_gain(dt, /*weld=*/false);
  p.mu = hoap1().mu;
  const Simulator sim = fixture::make_simulator(hoap1(), p);
  World world(hoap1().model, p, hoap1().kp, hoap1().kd);
  world.set_body_states(sim.initial_state());
  const auto refs = all_joints_ramp(sim, 0.5, 0.0, 0.5);
  std::vector<double> ne;
  double worst = 0.0, largest = 0.0;
  for (int64_t i = 1; i < static_cast<int64_t>(refs.size() / 20); ++i) {
    world.step(&refs[static_cast<size_t>(i * 20)]);
    world.subtree_torques(ne);
    for (int j = 0; j < 20; ++j) {
      worst = std::max(worst, std::fabs(ne[static_cast<size_t>(j)] - world.joint_torque(j)));
      largest = std::max(largest, std::fabs(world.joint_torque(j)));
    }
  }
  // They agree to a fraction of a percent of the largest torque (the remainder is the
  // joints' error-reduction terms, which act on positions, not as forces).
  EXPECT_GT(largest, 0.3);
  EXPECT_LT(worst, 0.005 * largest) << "worst difference " << worst << " N m of " << largest;
}

TEST(HighGain, WeldingHeldJointsKeepsTheStandingRobotWhereItIs) {
  // Same episode (only the knees move), welded and not: the same physics, so the same
  // final pose to within the constraint solver's residuals.
  std::vector<Simulator> sims;
  for (bool weld : {false, true}) {
    PhysicsParams p = high_gain(0.005, weld);
    p.mu = hoap1().mu;
    sims.emplace_back(hoap1().model, p, hoap1().kp, hoap1().kd, hoap1().standby, 0.5, 0);
  }
  std::vector<double> refs;
  for (int i = 0; i < 600; ++i) {
    std::vector<double> q = hoap1().standby;
    for (const char* name : {"right_knee", "left_knee"}) q[static_cast<size_t>(joint(name))] += 0.0005 * std::min(i, 300);
    refs.insert(refs.end(), q.begin(), q.end());
  }
  EpisodeResult r[2];
  for (int k = 0; k < 2; ++k) r[k] = sims[static_cast<size_t>(k)].run_reference(refs.data(), 600, feet_only(sims[static_cast<size_t>(k)]));
  ASSERT_FALSE(r[0].fell || r[1].fell);
  for (size_t i = 0; i < r[0].final_points.size(); ++i) EXPECT_NEAR(r[0].final_points[i], r[1].final_points[i], 1e-4);
  for (int j = 0; j < 20; ++j)
    EXPECT_NEAR(r[0].peak_torque[static_cast<size_t>(j)], r[1].peak_torque[static_cast<size_t>(j)], 0.05) << j;
}

TEST(HighGain, TheSameEpisodeTwiceGivesIdenticalBits) {
  const Simulator sim = fixture::make_simulator(hoap1(), high_gain(0.005));
  const auto refs = all_joints_ramp(sim, 0.5, 0.5);
  const int64_t n = static_cast<int64_t>(refs.size() / 20);
  const auto a = sim.run_reference(refs.data(), n, feet_only(sim));
  const auto b = sim.run_reference(refs.data(), n, feet_only(sim));
  EXPECT_EQ(0, std::memcmp(a.final_links.data(), b.final_links.data(), a.final_links.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(a.peak_torque.data(), b.peak_torque.data(), a.peak_torque.size() * sizeof(double)));
}

TEST(HighGain, BadPhysicsSettingsAreRejectedByName) {
  for (double dt : {0.0, -0.001, std::nan(""), std::numeric_limits<double>::infinity()}) {
    PhysicsParams p = high_gain(dt);
    try {
      fixture::make_simulator(hoap1(), p);
      ADD_FAILURE() << "dt " << dt << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("dt"), std::string::npos) << e.what();
    }
  }
  PhysicsParams p = high_gain(0.005);
  p.iterations = 0;
  EXPECT_THROW(fixture::make_simulator(hoap1(), p), std::invalid_argument);
  // Welding is a high-gain notion: a PD world refuses it.
  PhysicsParams pd;
  EXPECT_THROW(World(hoap1().model, pd, hoap1().kp, hoap1().kd, std::vector<char>(20, 1), hoap1().standby),
               std::invalid_argument);
  // A weld has no force limit: motors capped at the joints' efforts refuse it...
  PhysicsParams capped = high_gain(0.001);
  capped.high_gain_effort_limit = true;
  EXPECT_THROW(World(hoap1().model, capped, hoap1().kp, hoap1().kd, std::vector<char>(20, 1), hoap1().standby),
               std::invalid_argument);
  // ...and a simulator with them settles and runs unwelded.
  EXPECT_NO_THROW(fixture::make_simulator(hoap1(), capped));
}
