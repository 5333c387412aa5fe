// World: one ODE world holding one robot on a floor, with PD servos on every actuated
// joint. Bodies sit at their link's centre of mass with the link's axes; hinge angles
// follow the URDF convention (child relative to parent, about the joint axis).
#pragma once
#include <ode/ode.h>

#include <array>
#include <limits>
#include <vector>

#include "model.hpp"

namespace evohum {

struct PhysicsParams {
  double dt = 0.001;               // s
  int iterations = 20;             // QuickStep solver iterations
  double gravity = 9.81;           // m/s^2, pulls along -z
  double mu = 0.8;                 // Coulomb friction (friction pyramid)
  double contact_erp = 0.2;        // contact softness (ODE soft ERP / CFM)
  double contact_cfm = 1e-5;
  double world_erp = 0.2;          // joint error reduction
  double world_cfm = 1e-9;
  int max_contacts = 8;            // per colliding geom pair
  int self_collision_min_hops = 3; // links this many joints apart or more collide; 0: never
};

// Dynamic state of one body: position (3), quaternion wxyz (4), linear and angular
// velocity (3 + 3), all in the world frame.
using BodyState = std::array<double, 13>;

class World {
 public:
  World(const RobotModel& model, const PhysicsParams& params, const std::vector<double>& kp,
        const std::vector<double>& kd);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Place every link by forward kinematics (root pose + joint angles), at rest.
  void set_kinematic_pose(const Eigen::Isometry3d& root_pose, const std::vector<double>& q);
  void set_body_states(const std::vector<BodyState>& states);
  std::vector<BodyState> body_states() const;
  void body_states(std::vector<BodyState>& out) const;  // into out, reusing its storage

  // One physics step: PD torques towards q_ref (n_dof angles, rad), collisions, QuickStep.
  void step(const double* q_ref);
  // Apply an external world-frame force (N) at the root link's centre of mass for the
  // next step only (used to push a robot over in tests).
  void push_root(const Eigen::Vector3d& force);

  double joint_angle(int joint) const;  // rad
  double joint_rate(int joint) const;   // rad/s
  Eigen::Isometry3d link_pose(int link) const;  // link frame in the world
  // Per geom (links in order, boxes in order): touched the floor in the last step.
  const std::vector<char>& ground_contact() const { return ground_contact_; }
  int n_geoms() const { return static_cast<int>(geom_link_.size()); }
  int geom_link(int geom) const { return geom_link_[static_cast<size_t>(geom)]; }
  // False if any body's state is non-finite or moves faster than the bounds.
  bool state_is_sane(double max_speed, double max_angular_speed) const;
  const RobotModel& model() const { return model_; }

 private:
  static void near_callback(void* data, dGeomID a, dGeomID b);
  void collide(dGeomID a, dGeomID b);

  const RobotModel& model_;
  PhysicsParams params_;
  std::vector<double> kp_, kd_, effort_;
  dWorldID world_ = nullptr;
  dSpaceID space_ = nullptr;
  dGeomID floor_ = nullptr;
  dJointGroupID contacts_ = nullptr;
  std::vector<dBodyID> bodies_;
  std::vector<dJointID> joints_;          // model joint order (actuated, then fixed)
  std::vector<int> geom_link_;
  std::vector<char> ground_contact_;
  std::vector<char> link_pairs_collide_;  // n_links x n_links
  std::vector<dContact> contact_buffer_;
};

}  // namespace evohum
