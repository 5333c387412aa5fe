// The world's torque read-back for high-gain servos: a hinge's torque from ODE's joint
// feedback, and a welded joint's from the Newton-Euler balance of the links it carries
// (World::step, in world.cpp, calls them).
#include "world.hpp"

#include <vector>

namespace evohum {

double World::hinge_feedback_torque(int joint) const {
  // feedback t1 is the torque on body 1 (the child) about its centre of mass; taken
  // about the hinge anchor, its component along the axis is the motor's (and stop's)
  // torque: the hinge's other rows act perpendicular to the axis.
  // (Lever and axis as they were when the solver computed the forces.)
  const size_t k = static_cast<size_t>(joint);
  const dJointFeedback& fb = feedback_[k];
  const Eigen::Vector3d f(fb.f1[0], fb.f1[1], fb.f1[2]), t(fb.t1[0], fb.t1[1], fb.t1[2]);
  return (t - pre_lever_[k].cross(f)).dot(pre_axis_[k]);
}

void World::subtree_torques(std::vector<double>& out) const {
  const auto& links = model_.links();
  const auto& joints = model_.joints();
  const size_t n_links = links.size();
  const double inv_dt = 1.0 / params_.dt;
  const Eigen::Vector3d g(0, 0, -params_.gravity);
  // Per link, about the world origin: the wrench the rest of the world (gravity,
  // contacts) exerts, minus the rate of change of the link's angular momentum.
  std::vector<Eigen::Vector3d> force(n_links), moment(n_links);
  // The step's forces act on the configuration at its start (as ODE's solver has it):
  // positions, inertia and the gyroscopic term from then, accelerations from the
  // velocity change the step made.
  for (size_t l = 0; l < n_links; ++l) {
    Eigen::Vector3d x, v, w;
    link_motion(l, x, v, w);
    const Eigen::Vector3d a = (v - pre_v_[l]) * inv_dt, alpha = (w - pre_w_[l]) * inv_dt;
    const Eigen::Matrix3d R = pre_pose_[l].linear();
    const Eigen::Matrix3d I = R * links[l].inertia * R.transpose();
    const Eigen::Vector3d net = links[l].mass * (g - a);  // external minus inertial force
    force[l] = net;
    moment[l] = pre_x_[l].cross(net) - (I * alpha + pre_w_[l].cross(I * pre_w_[l]));
  }
  for (size_t c = 0; c < contact_records_.size(); ++c) {
    const auto& rec = contact_records_[c];
    const auto& fb = contact_feedback_[c];
    const Eigen::Vector3d f1(fb.f1[0], fb.f1[1], fb.f1[2]), f2(fb.f2[0], fb.f2[1], fb.f2[2]);
    if (rec.link_a >= 0) {
      force[static_cast<size_t>(rec.link_a)] += f1;
      moment[static_cast<size_t>(rec.link_a)] += rec.pos.cross(f1);
    }
    if (rec.link_b >= 0) {
      force[static_cast<size_t>(rec.link_b)] += f2;
      moment[static_cast<size_t>(rec.link_b)] += rec.pos.cross(f2);
    }
  }
  out.assign(static_cast<size_t>(model_.n_dof()), 0.0);
  for (int i = 0; i < model_.n_dof(); ++i) {
    const auto& joint = joints[static_cast<size_t>(i)];
    const Eigen::Isometry3d& child = pre_pose_[static_cast<size_t>(joint.child)];
    const Eigen::Vector3d p = child.translation(), axis = child.linear() * joint.axis;
    Eigen::Vector3d f = Eigen::Vector3d::Zero(), m = Eigen::Vector3d::Zero();
    for (int l : subtree_[static_cast<size_t>(i)]) {
      f += force[static_cast<size_t>(l)];
      m += moment[static_cast<size_t>(l)];
    }
    // The joint supplies what the subtree lacks: minus the net external moment about p.
    out[static_cast<size_t>(i)] = -(m - p.cross(f)).dot(axis);
  }
}

}  // namespace evohum
