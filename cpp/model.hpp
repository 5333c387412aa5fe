// RobotModel: an articulated body read from URDF with urdfdom, in the form the ODE
// world needs (links in topological order, actuated joints in a chosen order, boxes).
#pragma once
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace evohum {

class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Box {
  std::string name;          // the URDF <collision name=...>, or "<link>/<index>"
  Eigen::Vector3d size;      // full extents, m
  Eigen::Isometry3d origin;  // in the link frame
};

struct LinkSpec {
  std::string name;
  double mass = 0.0;                   // kg
  Eigen::Vector3d com = Eigen::Vector3d::Zero();          // in the link frame, m
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Identity();  // about the CoM, link axes, kg m^2
  std::vector<Box> boxes;
  int parent_joint = -1;  // index into RobotModel::joints(), -1 for the root
};

enum class JointType { Revolute, Continuous, Fixed };

struct JointSpec {
  std::string name;
  JointType type = JointType::Revolute;
  int parent = -1;           // link index
  int child = -1;            // link index
  Eigen::Isometry3d origin;  // parent link frame -> child link frame at q = 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit, in the child frame
  double lower = 0.0, upper = 0.0;  // rad (+-inf for continuous)
  double effort = 0.0;              // N m
  double velocity = 0.0;            // rad/s
};

class RobotModel {
 public:
  // Parses a URDF file. joint_order lists the actuated (revolute/continuous) joints in
  // the order the caller wants them; empty = depth-first order of the tree. Throws
  // ModelError naming the problem (file missing, XML/URDF errors from urdfdom, joint
  // types or geometry evohum cannot simulate, missing inertials, bad joint_order).
  static RobotModel from_urdf_file(const std::string& path,
                                   const std::vector<std::string>& joint_order = {});
  static RobotModel from_urdf_string(const std::string& xml,
                                     const std::vector<std::string>& joint_order = {},
                                     const std::string& source_name = "<string>");

  const std::vector<LinkSpec>& links() const { return links_; }  // root first
  // Actuated joints first (indices 0..n_dof-1, in joint_order), then fixed joints.
  const std::vector<JointSpec>& joints() const { return joints_; }
  int n_dof() const { return n_dof_; }
  double total_mass() const;
  int link_index(const std::string& name) const;   // -1 if absent
  int joint_index(const std::string& name) const;  // -1 if absent

  // World frame of every link (root first), given the root's world pose and the
  // actuated joint angles q (n_dof values, rad).
  std::vector<Eigen::Isometry3d> forward_kinematics(const Eigen::Isometry3d& root_pose,
                                                    const std::vector<double>& q) const;

 private:
  std::vector<LinkSpec> links_;
  std::vector<JointSpec> joints_;
  int n_dof_ = 0;
};

}  // namespace evohum
