// Loading URDF models: the packaged HOAP-1 and the errors for models evohum cannot use.
#include <gtest/gtest.h>

#include <cmath>

#include "hoap1_fixture.hpp"
#include "model.hpp"
#include "world.hpp"

using namespace evohum;

namespace {

double box_z_extent(const RobotModel& model, const std::vector<Eigen::Isometry3d>& frames, bool top) {
  double best = top ? -1e9 : 1e9;
  for (size_t i = 0; i < frames.size(); ++i)
    for (const auto& box : model.links()[i].boxes)
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner(((c & 1) ? 0.5 : -0.5) * box.size.x(), ((c & 2) ? 0.5 : -0.5) * box.size.y(),
                                     ((c & 4) ? 0.5 : -0.5) * box.size.z());
        const double z = (frames[i] * box.origin * corner).z();
        best = top ? std::max(best, z) : std::min(best, z);
      }
  return best;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ModelError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Model, Hoap1HasTwentyJointsInHoapOrderAndSixKilograms) {
  const auto h = fixture::load_hoap1();
  ASSERT_EQ(h.model.n_dof(), 20);
  EXPECT_EQ(h.model.links().size(), 21u);
  EXPECT_EQ(h.model.joints()[0].name, "right_hip_yaw");
  EXPECT_EQ(h.model.joints()[3].name, "right_knee");
  EXPECT_EQ(h.model.joints()[9].name, "right_elbow");
  EXPECT_EQ(h.model.joints()[12].name, "left_hip_pitch");
  EXPECT_EQ(h.model.joints()[19].name, "left_elbow");
  EXPECT_NEAR(h.model.total_mass(), 6.0, 0.12);
  EXPECT_EQ(h.model.links()[0].name, "torso");
}

TEST(Model, Hoap1Is483MillimetresTallInTheZeroPose) {
  const auto h = fixture::load_hoap1();
  const auto frames = h.model.forward_kinematics(Eigen::Isometry3d::Identity(), std::vector<double>(20, 0.0));
  const double height = box_z_extent(h.model, frames, true) - box_z_extent(h.model, frames, false);
  EXPECT_NEAR(height, 0.483, 0.01);
}

TEST(Model, OdeHingeAnglesEqualTheKinematicPose) {
  // The world measures every hinge as the URDF defines it: pose the robot by forward
  // kinematics at random angles and read them back from ODE.
  const auto h = fixture::load_hoap1();
  World world(h.model, PhysicsParams{}, h.kp, h.kd);
  std::vector<double> q(20);
  for (int trial = 0; trial < 5; ++trial) {
    for (int i = 0; i < 20; ++i) {
      const auto& j = h.model.joints()[static_cast<size_t>(i)];
      const double u = std::fmod(0.37 * (i + 1) * (trial + 1), 1.0);
      q[static_cast<size_t>(i)] = j.lower + (j.upper - j.lower) * u;
    }
    Eigen::Isometry3d root = Eigen::Isometry3d::Identity();
    root.translation() << 0.1, -0.2, 0.5;
    root.linear() = Eigen::AngleAxisd(0.3 * trial, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    world.set_kinematic_pose(root, q);
    for (int i = 0; i < 20; ++i) EXPECT_NEAR(world.joint_angle(i), q[static_cast<size_t>(i)], 1e-9) << i;
    const auto frames = h.model.forward_kinematics(root, q);
    for (size_t l = 0; l < frames.size(); ++l)
      EXPECT_LT((world.link_pose(static_cast<int>(l)).translation() - frames[l].translation()).norm(), 1e-12);
  }
}

TEST(Model, ErrorsNameTheProblem) {
  const std::string data = EVOHUM_TEST_DATA_DIR;
  EXPECT_NE(error_of([] { RobotModel::from_urdf_file("/nonexistent/robot.urdf"); }).find("cannot open"),
            std::string::npos);
  EXPECT_NE(error_of([] { RobotModel::from_urdf_string("<robot name='x'><link name='a'>"); }).find("not a valid URDF"),
            std::string::npos);
  EXPECT_NE(error_of([&] { RobotModel::from_urdf_file(data + "/not_a_box.urdf"); }).find("not a box"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              RobotModel::from_urdf_string("<robot name='x'><link name='a'/></robot>");
            }).find("needs an <inertial>"),
            std::string::npos);
  const std::string models = EVOHUM_MODELS_DIR;
  EXPECT_NE(error_of([&] { RobotModel::from_urdf_file(models + "/hoap1.urdf", {"right_hip_yaw", "no_such_joint"}); })
                .find("'no_such_joint'"),
            std::string::npos);
  EXPECT_NE(error_of([&] { RobotModel::from_urdf_file(models + "/hoap1.urdf", {"right_hip_yaw"}); })
                .find("leaves out"),
            std::string::npos);
}

TEST(Model, PhysicalNonsenseIsRefusedNamingTheElementAndValue) {
  // One link and one hinge; each case changes one number of it.
  auto robot = [](const std::string& box_origin, const std::string& mass, const std::string& axis,
                  const std::string& limit, const std::string& child) {
    return "<robot name='r'><link name='a'><inertial><mass value='1'/>"
           "<inertia ixx='1e-3' ixy='0' ixz='0' iyy='1e-3' iyz='0' izz='1e-3'/></inertial></link>"
           "<link name='b'><inertial><mass value='" + mass + "'/>"
           "<inertia ixx='1e-3' ixy='0' ixz='0' iyy='1e-3' iyz='0' izz='1e-3'/></inertial>"
           "<collision name='box'><origin xyz='" + box_origin + "'/><geometry><box size='0.1 0.1 0.1'/></geometry>"
           "</collision></link><joint name='j' type='revolute'><parent link='a'/><child link='" + child + "'/>"
           "<axis xyz='" + axis + "'/><limit " + limit + " effort='1' velocity='1'/></joint></robot>";
  };
  const std::string ok_limit = "lower='-1' upper='1'";
  EXPECT_EQ(error_of([&] { RobotModel::from_urdf_string(robot("0 0 0", "1", "0 1 0", ok_limit, "b")); }), "");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {robot("0 0 1e30", "1", "0 1 0", ok_limit, "b"), "<collision name='box'> <origin>: xyz z = 1e+30 is outside"},
      {robot("0 nan 0", "1", "0 1 0", ok_limit, "b"), "[nan]"},
      {robot("0 0 0", "0", "0 1 0", ok_limit, "b"), "<inertial>: mass = 0"},
      {robot("0 0 0", "-2", "0 1 0", ok_limit, "b"), "mass = -2"},
      {robot("0 0 0", "1", "0 0 0", ok_limit, "b"), "zero axis"},
      {robot("0 0 0", "1", "0 1 0", "lower='1' upper='-1'", "b"), "lower > upper (lower = 1, upper = -1)"},
      {robot("0 0 0", "1", "0 1 0", "lower='-1000' upper='1'", "b"), "lower = -1000 is outside a joint's range"},
      {robot("0 0 0", "1", "0 1 0", ok_limit, "a"), "the link tree has a loop"},
  };
  for (const auto& [xml, fragment] : cases) {
    const std::string error = error_of([&] { RobotModel::from_urdf_string(xml, {}, "robot.urdf"); });
    EXPECT_NE(error.find(fragment), std::string::npos) << error << " / wanted: " << fragment;
    EXPECT_NE(error.find("robot.urdf"), std::string::npos) << error;
  }
}

