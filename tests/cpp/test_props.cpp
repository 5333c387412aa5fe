// Props: free bodies besides the robot (a ball to kick). A dropped ball bounces and
// comes to rest, a ball hit by a moving link gains momentum in the link's direction, and
// a prop is part of the episode's state: the same bits with the prefix cache on and off,
// with welds rebuilt around it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "hoap1_fixture.hpp"

using namespace evohum;
using fixture::hoap1;

namespace {

int joint(const std::string& name) { return hoap1().model.joint_index(name); }

// A tennis ball (6.7 cm, 58 g) at `position`.
PropSpec ball(Eigen::Vector3d position) {
  PropSpec p;
  p.name = "ball";
  p.radius = 0.0335;
  p.mass = 0.058;
  p.friction = 0.6;
  p.rolling_friction = 0.002;
  p.restitution = 0.7;
  p.position = position;
  return p;
}

PhysicsParams high_gain() {
  PhysicsParams p;
  p.servo = Servo::HighGain;
  return p;
}

// steps x 20: standby, with the right hip pitch swung forward by `swing` rad over the
// first 0.2 s (3 rad/s for 0.6 rad) and held.
std::vector<double> swing_right_leg(int64_t steps, double swing) {
  std::vector<double> refs;
  for (int64_t i = 0; i < steps; ++i) {
    std::vector<double> q = hoap1().standby;
    q[static_cast<size_t>(joint("right_hip_pitch"))] -= swing * std::min<double>(static_cast<double>(i), 200.0) / 200.0;
    refs.insert(refs.end(), q.begin(), q.end());
  }
  return refs;
}

// Right foot's toe is about 5.7 cm ahead of the ankle: a ball 1 cm beyond it.
const Eigen::Vector3d kBallBeforeRightFoot(0.10, -0.039, 0.0335);

}  // namespace

TEST(Props, ADroppedBallBouncesAndComesToRest) {
  const Simulator sim = fixture::make_simulator(hoap1());
  EpisodeSettings s;
  s.props = {ball(Eigen::Vector3d(0.3, 0.0, 0.3))};
  s.record_every = 1;
  std::vector<double> refs;
  for (int i = 0; i < 3000; ++i) refs.insert(refs.end(), hoap1().standby.begin(), hoap1().standby.end());
  const auto r = sim.run_reference(refs.data(), 3000, s);
  const auto& z = r.recording.props;  // frames x 1 x 7
  // Falls to the floor, rises again (a bounce), and ends resting on it.
  size_t first_low = 0;
  while (first_low < static_cast<size_t>(r.recording.frames) && z[7 * first_low + 2] > 0.034) ++first_low;
  ASSERT_LT(first_low, static_cast<size_t>(r.recording.frames)) << "the ball never reached the floor";
  double rebound = 0.0;
  for (size_t f = first_low; f < static_cast<size_t>(r.recording.frames); ++f) rebound = std::max(rebound, z[7 * f + 2]);
  EXPECT_GT(rebound, 0.0335 + 0.05) << "no bounce";
  EXPECT_LT(rebound, 0.3) << "a bounce gained energy";
  EXPECT_NEAR(r.final_props[2], 0.0335, 1e-3);  // resting on the floor
  EXPECT_NEAR(r.final_props[0], 0.3, 1e-6);      // straight down: no drift
  EXPECT_NEAR(r.final_props[1], 0.0, 1e-6);
  EXPECT_GT(r.prop_peak_speed[0], 2.0);          // sqrt(2 g 0.27) = 2.3 m/s at the floor
  EXPECT_EQ(r.prop_first_contact_step[0], -1);   // the robot never touched it
  EXPECT_EQ(r.prop_first_contact_link[0], -1);
}

TEST(Props, ABallHitByASwingingFootGainsMomentumInItsDirection) {
  const Simulator sim = fixture::make_simulator(hoap1(), high_gain());
  EpisodeSettings s;
  s.props = {ball(kBallBeforeRightFoot)};
  s.record_every = 1;
  const auto refs = swing_right_leg(1000, 0.6);
  const auto r = sim.run_reference(refs.data(), 1000, s);
  ASSERT_GE(r.prop_first_contact_step[0], 0) << "the foot never touched the ball";
  EXPECT_EQ(r.prop_first_contact_link[0], hoap1().model.link_index("right_foot"));
  // Before the touch the ball rests; after it, it moves forward (+x), nearly straight.
  const auto& rec = r.recording.props;
  const size_t touch = static_cast<size_t>(r.prop_first_contact_step[0]);  // frame i is after step i
  EXPECT_NEAR(rec[7 * (touch - 1)], kBallBeforeRightFoot.x(), 1e-4);
  const double dx = r.final_props[0] - kBallBeforeRightFoot.x(), dy = r.final_props[1] - kBallBeforeRightFoot.y();
  EXPECT_GT(dx, 0.1);
  EXPECT_LT(std::fabs(dy), 0.3 * dx);
  EXPECT_GT(r.prop_peak_speed[0], 0.3);
  // Without the swing, the ball stays where it was put.
  const auto still = swing_right_leg(1000, 0.0);
  const auto r0 = sim.run_reference(still.data(), 1000, s);
  EXPECT_EQ(r0.prop_first_contact_step[0], -1);
  EXPECT_NEAR(r0.final_props[0], kBallBeforeRightFoot.x(), 1e-4);
}

TEST(Props, ABallIsPartOfTheStateThePrefixCacheStores) {
  // A welded high-gain world rebuilds at each change of the held joints: the prop must
  // travel through every rebuild and every stored state. A second episode sharing the
  // first half of the references starts from a stored state; it must give the bits of
  // the same episode with the cache off.
  Simulator cached = fixture::make_simulator(hoap1(), high_gain());
  Simulator uncached = fixture::make_simulator(hoap1(), high_gain());
  uncached.set_prefix_cache_capacity(0);
  EpisodeSettings s;
  s.points = hoap1().points;
  s.props = {ball(kBallBeforeRightFoot)};
  auto refs = swing_right_leg(1500, 0.6);
  auto other = refs;  // the same kick, then the left arm moves after 0.6 s
  for (int64_t i = 600; i < 1500; ++i)
    other[static_cast<size_t>(i * 20 + joint("left_shoulder_pitch"))] -= 0.001 * static_cast<double>(i - 600);
  cached.run_reference(refs.data(), 1500, s);
  const auto a = cached.run_reference(other.data(), 1500, s);
  EXPECT_GT(cached.prefix_cache_stats().resumed, 0) << "the second episode did not start from a stored state";
  const auto b = uncached.run_reference(other.data(), 1500, s);
  ASSERT_EQ(a.final_props.size(), 7u);
  EXPECT_EQ(0, std::memcmp(a.final_props.data(), b.final_props.data(), 7 * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(a.final_links.data(), b.final_links.data(), a.final_links.size() * sizeof(double)));
  EXPECT_EQ(a.prop_first_contact_step, b.prop_first_contact_step);
  EXPECT_EQ(a.prop_peak_speed, b.prop_peak_speed);
  EXPECT_GT(a.final_props[0] - kBallBeforeRightFoot.x(), 0.1);  // the kick happened in both
}

TEST(Props, ABadPropIsRefusedNamingIt) {
  const Simulator sim = fixture::make_simulator(hoap1());
  EpisodeSettings s;
  auto p = ball(kBallBeforeRightFoot);
  p.radius = -1;
  s.props = {p};
  try {
    sim.validate_settings(s);
    FAIL() << "a negative radius was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("prop 'ball': radius"), std::string::npos) << e.what();
  }
  s.props = {ball(kBallBeforeRightFoot), ball(kBallBeforeRightFoot)};
  EXPECT_THROW(sim.validate_settings(s), std::invalid_argument);  // two props named 'ball'
}
