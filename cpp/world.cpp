#include "world.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

#include "ode_errors.hpp"

namespace evohum {
namespace {

void to_ode(const Eigen::Matrix3d& r, dMatrix3 out) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out[4 * i + j] = r(i, j);
    out[4 * i + 3] = 0.0;
  }
}

// Number of joints on the tree path between two links.
int tree_distance(const RobotModel& model, int a, int b) {
  auto depth_chain = [&](int link) {
    std::vector<int> chain{link};
    while (model.links()[static_cast<size_t>(link)].parent_joint >= 0) {
      link = model.joints()[static_cast<size_t>(model.links()[static_cast<size_t>(link)].parent_joint)].parent;
      chain.push_back(link);
    }
    return chain;  // link ... root
  };
  const auto ca = depth_chain(a), cb = depth_chain(b);
  for (size_t i = 0; i < ca.size(); ++i)
    for (size_t j = 0; j < cb.size(); ++j)
      if (ca[i] == cb[j]) return static_cast<int>(i + j);
  return 1 << 20;
}

}  // namespace

Servo servo_from_name(const std::string& name) {
  if (name == "pd") return Servo::Pd;
  if (name == "high_gain") return Servo::HighGain;
  throw std::invalid_argument("unknown servo '" + name + "': use 'pd' or 'high_gain'");
}

std::string servo_name(Servo servo) { return servo == Servo::Pd ? "pd" : "high_gain"; }

Stepper stepper_from_name(const std::string& name) {
  if (name == "quickstep") return Stepper::QuickStep;
  if (name == "dantzig") return Stepper::Dantzig;
  throw std::invalid_argument("unknown stepper '" + name + "': use 'quickstep' or 'dantzig'");
}

std::string stepper_name(Stepper stepper) { return stepper == Stepper::QuickStep ? "quickstep" : "dantzig"; }

EffortWeld effort_weld_from_name(const std::string& name) {
  if (name == "never") return EffortWeld::Never;
  if (name == "within_effort") return EffortWeld::WithinEffort;
  throw std::invalid_argument("unknown effort_weld '" + name + "': use 'never' or 'within_effort'");
}

std::string effort_weld_name(EffortWeld mode) { return mode == EffortWeld::Never ? "never" : "within_effort"; }

std::vector<double> scaled_efforts(const RobotModel& model, const PhysicsParams& params) {
  if (!(params.effort_scale > 0) || !std::isfinite(params.effort_scale))
    throw std::invalid_argument("effort_scale should be a positive finite number, got " +
                                std::to_string(params.effort_scale));
  std::vector<double> effort;
  effort.reserve(model.joints().size());
  for (const auto& joint : model.joints()) effort.push_back(joint.effort * params.effort_scale);
  return effort;
}

World::World(const RobotModel& model, const PhysicsParams& params, const std::vector<double>& kp,
             const std::vector<double>& kd, const std::vector<char>& welded,
             const std::vector<double>& weld_angles, const std::vector<PropSpec>& props)
    : model_(model), params_(params), kp_(kp), kd_(kd), props_(props) {
  ensure_ode_initialised();
  const int n_dof = model.n_dof();
  if (static_cast<int>(kp.size()) != n_dof || static_cast<int>(kd.size()) != n_dof)
    throw std::invalid_argument("kp.size and kd.size should be " + std::to_string(n_dof));
  const bool any_weld = std::any_of(welded.begin(), welded.end(), [](char c) { return c != 0; });
  if (any_weld) {
    if (params.servo != Servo::HighGain)
      throw std::invalid_argument("welded joints need the high_gain servo (a PD joint is not rigid)");
    if (params.high_gain_effort_limit && params.effort_weld != EffortWeld::WithinEffort)
      throw std::invalid_argument("welded joints have no force limit: no welding with high_gain_effort_limit "
                                  "unless effort_weld is 'within_effort'");
    if (static_cast<int>(welded.size()) != n_dof || static_cast<int>(weld_angles.size()) != n_dof)
      throw std::invalid_argument("welded.size and weld_angles.size should be " + std::to_string(n_dof));
  }
  world_ = dWorldCreate();
  space_ = dSimpleSpaceCreate(nullptr);
  contacts_ = dJointGroupCreate(0);
  dWorldSetGravity(world_, 0, 0, -params.gravity);
  dWorldSetERP(world_, params.world_erp);
  dWorldSetCFM(world_, params.world_cfm);
  if (std::isfinite(params.contact_max_correcting_vel))
    dWorldSetContactMaxCorrectingVel(world_, params.contact_max_correcting_vel);
  dWorldSetQuickStepNumIterations(world_, params.iterations);
  dWorldSetAutoDisableFlag(world_, 0);
  floor_ = dCreatePlane(space_, 0, 0, 1, 0);
  dGeomSetData(floor_, nullptr);

  weld_angles_.assign(static_cast<size_t>(n_dof), 0.0);
  kinematics_.resize(model.links().size());
  pose_known_.assign(model.links().size(), 0);
  motion_known_.assign(model.links().size(), 0);
  if (any_weld)
    build_welded(welded, weld_angles);
  else
    build_one_body_per_link();
  ground_contact_.assign(geom_link_.size(), 0);
  build_props();

  effort_ = scaled_efforts(model, params);
  for (int i = 0; i < n_dof; ++i) velocity_.push_back(model.joints()[static_cast<size_t>(i)].velocity);
  applied_torque_.assign(static_cast<size_t>(n_dof), 0.0);
  demanded_torque_.assign(static_cast<size_t>(n_dof), 0.0);
  if (params.servo == Servo::HighGain) set_up_torque_feedback();

  const size_t n_links = model.links().size();
  link_pairs_collide_.assign(n_links * n_links, 0);
  if (params.self_collision_min_hops > 0)
    for (size_t a = 0; a < n_links; ++a)
      for (size_t b = 0; b < n_links; ++b)
        link_pairs_collide_[a * n_links + b] =
            a != b && link_body_[a] != link_body_[b] &&
            tree_distance(model, static_cast<int>(a), static_cast<int>(b)) >= params.self_collision_min_hops;
  contact_buffer_.resize(static_cast<size_t>(std::max(1, params.max_contacts)));
}

void World::set_up_torque_feedback() {
  const int n_dof = model_.n_dof();
  // Feedback records the constraint forces of every step (it does not change them).
  feedback_.resize(static_cast<size_t>(n_dof));
  for (int i = 0; i < n_dof; ++i) {
    dJointID j = joints_[static_cast<size_t>(i)];
    if (!j) continue;
    dJointSetHingeParam(j, dParamFMax, params_.high_gain_effort_limit ? effort_[static_cast<size_t>(i)]
                                                                     : params_.high_gain_max_torque);
    dJointSetHingeParam(j, dParamVel, 0.0);
    dJointSetFeedback(j, &feedback_[static_cast<size_t>(i)]);
  }
  // The links each joint carries (its child and everything below), for subtree_torques.
  const auto& links = model_.links();
  subtree_.assign(static_cast<size_t>(n_dof), {});
  for (size_t l = 1; l < links.size(); ++l)
    for (size_t a = l; a != 0;) {  // walk up from l: every joint above l carries it
      const int ji = links[a].parent_joint;
      if (ji < n_dof) subtree_[static_cast<size_t>(ji)].push_back(static_cast<int>(l));
      a = static_cast<size_t>(model_.joints()[static_cast<size_t>(ji)].parent);
    }
  pre_x_.assign(links.size(), Eigen::Vector3d::Zero());
  pre_v_.assign(links.size(), Eigen::Vector3d::Zero());
  pre_w_.assign(links.size(), Eigen::Vector3d::Zero());
  pre_pose_.assign(links.size(), Eigen::Isometry3d::Identity());
  pre_lever_.assign(static_cast<size_t>(n_dof), Eigen::Vector3d::Zero());
  pre_axis_.assign(static_cast<size_t>(n_dof), Eigen::Vector3d::UnitZ());
}

dJointID World::make_hinge(const JointSpec& joint, const Eigen::Isometry3d& child_frame, dBodyID child,
                           dBodyID parent) {
  dJointID j = dJointCreateHinge(world_, nullptr);
  dJointAttach(j, child, parent);  // body1 = child: ODE's angle is body1 relative to body2
  const Eigen::Vector3d anchor = child_frame.translation();
  const Eigen::Vector3d axis = child_frame.linear() * joint.axis;
  dJointSetHingeAnchor(j, anchor.x(), anchor.y(), anchor.z());
  dJointSetHingeAxis(j, axis.x(), axis.y(), axis.z());
  if (joint.type == JointType::Revolute) {
    // ODE's stops must lie in [-pi, pi].
    dJointSetHingeParam(j, dParamLoStop, std::max(joint.lower, -M_PI));
    dJointSetHingeParam(j, dParamHiStop, std::min(joint.upper, M_PI));
  }
  return j;
}

void World::build_one_body_per_link() {
  const int n_dof = model_.n_dof();
  // Build at the zero pose: hinge angles are measured from the pose at attachment.
  const auto frames = model_.forward_kinematics(Eigen::Isometry3d::Identity(),
                                                std::vector<double>(static_cast<size_t>(n_dof), 0.0));
  const auto& links = model_.links();
  for (size_t i = 0; i < links.size(); ++i) {
    const auto& link = links[i];
    dBodyID body = dBodyCreate(world_);
    const Eigen::Vector3d p = frames[i] * link.com;
    dBodySetPosition(body, p.x(), p.y(), p.z());
    dMatrix3 r;
    to_ode(frames[i].linear(), r);
    dBodySetRotation(body, r);
    dMass mass;
    const auto& I = link.inertia;
    dMassSetParameters(&mass, link.mass, 0, 0, 0, I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2));
    dBodySetMass(body, &mass);
    bodies_.push_back(body);
    link_body_.push_back(static_cast<int>(i));
    for (const auto& box : link.boxes) {
      dGeomID g = dCreateBox(space_, box.size.x(), box.size.y(), box.size.z());
      dGeomSetBody(g, body);
      const Eigen::Vector3d offset = box.origin.translation() - link.com;
      dGeomSetOffsetPosition(g, offset.x(), offset.y(), offset.z());
      dMatrix3 gr;
      to_ode(box.origin.linear(), gr);
      dGeomSetOffsetRotation(g, gr);
      geom_link_.push_back(static_cast<int>(i));
      geoms_.push_back(g);
      dGeomSetData(g, reinterpret_cast<void*>(static_cast<uintptr_t>(geom_link_.size())));
    }
  }

  for (const auto& joint : model_.joints()) {
    const auto& child = frames[static_cast<size_t>(joint.child)];
    dBodyID c = bodies_[static_cast<size_t>(joint.child)];
    dBodyID p = bodies_[static_cast<size_t>(joint.parent)];
    dJointID j;
    if (joint.type == JointType::Fixed) {
      j = dJointCreateFixed(world_, nullptr);
      dJointAttach(j, c, p);
      dJointSetFixed(j);
    } else {
      j = make_hinge(joint, child, c, p);
    }
    joints_.push_back(j);
  }
}

// evohum-size: the rigid clusters, their bodies, geoms and hinges in one pass, in the order
// of ODE's creation calls, which sets QuickStep's row order and so the results' bits.
void World::build_welded(const std::vector<char>& welded, const std::vector<double>& weld_angles) {
  welded_world_ = true;
  const int n_dof = model_.n_dof();
  const auto& links = model_.links();
  const auto& joints = model_.joints();
  // Build with welded joints at their angles and the others at zero (hinge angles are
  // measured from the pose at attachment).
  std::vector<double> q_build(static_cast<size_t>(n_dof), 0.0);
  for (int i = 0; i < n_dof; ++i)
    if (welded[static_cast<size_t>(i)]) {
      q_build[static_cast<size_t>(i)] = weld_angles[static_cast<size_t>(i)];
      weld_angles_[static_cast<size_t>(i)] = weld_angles[static_cast<size_t>(i)];
    }
  const auto frames = model_.forward_kinematics(Eigen::Isometry3d::Identity(), q_build);

  // Rigid clusters: a link joins its parent's cluster across a fixed or welded joint.
  // Parents come first, so one pass suffices; a cluster's first link is its top.
  std::vector<int> cluster(links.size(), -1), top;
  for (size_t l = 0; l < links.size(); ++l) {
    const int ji = links[l].parent_joint;
    const bool rigid = ji >= 0 && (ji >= n_dof ? true : welded[static_cast<size_t>(ji)] != 0);
    if (rigid) {
      cluster[l] = cluster[static_cast<size_t>(joints[static_cast<size_t>(ji)].parent)];
    } else {
      cluster[l] = static_cast<int>(top.size());
      top.push_back(static_cast<int>(l));
    }
  }
  link_body_.assign(cluster.begin(), cluster.end());
  link_in_body_.assign(links.size(), Eigen::Isometry3d::Identity());

  for (size_t c = 0; c < top.size(); ++c) {
    // Mass properties in the world at the build pose, then in the body frame: origin at
    // the cluster's centre of mass, axes of its top link (ODE bodies sit at their CoM).
    double m = 0.0;
    Eigen::Vector3d mc = Eigen::Vector3d::Zero();
    for (size_t l = 0; l < links.size(); ++l)
      if (cluster[l] == static_cast<int>(c)) {
        m += links[l].mass;
        mc += links[l].mass * (frames[l] * links[l].com);
      }
    const Eigen::Vector3d com = mc / m;
    const Eigen::Matrix3d R = frames[static_cast<size_t>(top[c])].linear();
    Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
    for (size_t l = 0; l < links.size(); ++l)
      if (cluster[l] == static_cast<int>(c)) {
        const Eigen::Matrix3d Rl = frames[l].linear();
        const Eigen::Vector3d d = frames[l] * links[l].com - com;
        I += Rl * links[l].inertia * Rl.transpose() +
             links[l].mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
      }
    I = R.transpose() * I * R;
    Eigen::Isometry3d body_frame = Eigen::Isometry3d::Identity();
    body_frame.linear() = R;
    body_frame.translation() = com;

    dBodyID body = dBodyCreate(world_);
    dBodySetPosition(body, com.x(), com.y(), com.z());
    dMatrix3 r;
    to_ode(R, r);
    dBodySetRotation(body, r);
    dMass mass;
    dMassSetParameters(&mass, m, 0, 0, 0, I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2));
    dBodySetMass(body, &mass);
    bodies_.push_back(body);
    for (size_t l = 0; l < links.size(); ++l)
      if (cluster[l] == static_cast<int>(c)) link_in_body_[l] = body_frame.inverse() * frames[l];
  }
  // Geoms in link order (the geom numbering does not depend on welding).
  for (size_t l = 0; l < links.size(); ++l)
    for (const auto& box : links[l].boxes) {
      dGeomID g = dCreateBox(space_, box.size.x(), box.size.y(), box.size.z());
      dGeomSetBody(g, bodies_[static_cast<size_t>(cluster[l])]);
      const Eigen::Isometry3d in_body = link_in_body_[l] * box.origin;
      dGeomSetOffsetPosition(g, in_body.translation().x(), in_body.translation().y(), in_body.translation().z());
      dMatrix3 gr;
      to_ode(in_body.linear(), gr);
      dGeomSetOffsetRotation(g, gr);
      geom_link_.push_back(static_cast<int>(l));
      geoms_.push_back(g);
      dGeomSetData(g, reinterpret_cast<void*>(static_cast<uintptr_t>(geom_link_.size())));
    }
  for (size_t ji = 0; ji < joints.size(); ++ji) {
    const auto& joint = joints[ji];
    if (joint.type == JointType::Fixed || welded[ji]) {
      joints_.push_back(nullptr);
      continue;
    }
    joints_.push_back(make_hinge(joint, frames[static_cast<size_t>(joint.child)],
                                 bodies_[static_cast<size_t>(cluster[static_cast<size_t>(joint.child)])],
                                 bodies_[static_cast<size_t>(cluster[static_cast<size_t>(joint.parent)])]));
  }
}

World::~World() {
  if (contacts_) dJointGroupDestroy(contacts_);
  if (space_) dSpaceDestroy(space_);  // destroys its geoms
  if (world_) dWorldDestroy(world_);  // destroys bodies and joints
}

void World::set_kinematic_pose(const Eigen::Isometry3d& root_pose, const std::vector<double>& q) {
  const auto frames = model_.forward_kinematics(root_pose, q);
  std::vector<BodyState> states(model_.links().size());
  for (size_t i = 0; i < states.size(); ++i) {
    const Eigen::Vector3d p = frames[i] * model_.links()[i].com;
    const Eigen::Quaterniond r(frames[i].linear());
    states[i] = {p.x(), p.y(), p.z(), r.w(), r.x(), r.y(), r.z(), 0, 0, 0, 0, 0, 0};
  }
  set_body_states(states);
}

BodyState World::read(dBodyID body) {
  const dReal* p = dBodyGetPosition(body);
  const dReal* q = dBodyGetQuaternion(body);
  const dReal* v = dBodyGetLinearVel(body);
  const dReal* w = dBodyGetAngularVel(body);
  return {p[0], p[1], p[2], q[0], q[1], q[2], q[3], v[0], v[1], v[2], w[0], w[1], w[2]};
}

void World::write(dBodyID body, const BodyState& s) {
  dBodySetPosition(body, s[0], s[1], s[2]);
  const dQuaternion q{s[3], s[4], s[5], s[6]};
  dBodySetQuaternion(body, q);
  dBodySetLinearVel(body, s[7], s[8], s[9]);
  dBodySetAngularVel(body, s[10], s[11], s[12]);
}

void World::set_body_states(const std::vector<BodyState>& states) {
  const size_t n_links = model_.links().size();
  if (states.size() != n_links && states.size() != n_links + props_.size())
    throw std::invalid_argument("states.size should be " + std::to_string(n_links) + " (links) or " +
                                std::to_string(n_links + props_.size()) + " (links and props), got " +
                                std::to_string(states.size()));
  forget_kinematics();
  if (states.size() > n_links)
    for (size_t p = 0; p < props_.size(); ++p) write(prop_bodies_[p], states[n_links + p]);
  if (!welded_world_) {
    for (size_t i = 0; i < bodies_.size(); ++i) write(bodies_[i], states[i]);
    return;
  }
  std::vector<char> done(bodies_.size(), 0);
  for (size_t l = 0; l < n_links; ++l) {
    const size_t b = static_cast<size_t>(link_body_[l]);
    if (done[b]) continue;
    done[b] = 1;  // the cluster's top link sets the body
    const auto& s = states[l];
    const Eigen::Quaterniond ql(s[3], s[4], s[5], s[6]);
    Eigen::Isometry3d link = Eigen::Isometry3d::Identity();
    link.linear() = ql.normalized().toRotationMatrix();
    link.translation() = Eigen::Vector3d(s[0], s[1], s[2]) - link.linear() * model_.links()[l].com;
    const Eigen::Isometry3d body = link * link_in_body_[l].inverse();
    const Eigen::Vector3d w(s[10], s[11], s[12]);
    const Eigen::Vector3d v = Eigen::Vector3d(s[7], s[8], s[9]) +
                              w.cross(body.translation() - Eigen::Vector3d(s[0], s[1], s[2]));
    const Eigen::Quaterniond qb(body.linear());
    write(bodies_[b], {body.translation().x(), body.translation().y(), body.translation().z(), qb.w(), qb.x(),
                       qb.y(), qb.z(), v.x(), v.y(), v.z(), w.x(), w.y(), w.z()});
  }
}

std::vector<BodyState> World::body_states() const {
  std::vector<BodyState> states;
  body_states(states);
  return states;
}

void World::body_states(std::vector<BodyState>& states) const {
  const size_t n_links = model_.links().size();
  states.resize(n_links + props_.size());
  for (size_t p = 0; p < props_.size(); ++p) states[n_links + p] = read(prop_bodies_[p]);
  if (!welded_world_) {
    for (size_t i = 0; i < bodies_.size(); ++i) states[i] = read(bodies_[i]);
    return;
  }
  for (size_t l = 0; l < n_links; ++l) {
    Eigen::Vector3d x, v, w;
    const Eigen::Isometry3d pose = link_pose(static_cast<int>(l));
    link_motion(l, x, v, w);
    const Eigen::Quaterniond q(pose.linear());
    states[l] = {x.x(), x.y(), x.z(), q.w(), q.x(), q.y(), q.z(), v.x(), v.y(), v.z(), w.x(), w.y(), w.z()};
  }
}

void World::snapshot(std::vector<BodyState>& out) const {
  out.resize(bodies_.size() + prop_bodies_.size());
  for (size_t i = 0; i < bodies_.size(); ++i) out[i] = read(bodies_[i]);
  for (size_t p = 0; p < prop_bodies_.size(); ++p) out[bodies_.size() + p] = read(prop_bodies_[p]);
}

void World::restore(const std::vector<BodyState>& states) {
  forget_kinematics();
  for (size_t i = 0; i < bodies_.size(); ++i) write(bodies_[i], states[i]);
  for (size_t p = 0; p < prop_bodies_.size(); ++p) write(prop_bodies_[p], states[bodies_.size() + p]);
}

void World::forget_kinematics() {
  std::fill(pose_known_.begin(), pose_known_.end(), 0);
  std::fill(motion_known_.begin(), motion_known_.end(), 0);
}

void World::link_motion(size_t l, Eigen::Vector3d& x, Eigen::Vector3d& v, Eigen::Vector3d& w) const {
  LinkKinematics& k = kinematics_[l];
  if (!motion_known_[l]) {
    const Eigen::Isometry3d pose = link_pose(static_cast<int>(l));
    dBodyID body = bodies_[static_cast<size_t>(link_body_[l])];
    const dReal* p = dBodyGetPosition(body);
    const dReal* lv = dBodyGetLinearVel(body);
    const dReal* av = dBodyGetAngularVel(body);
    k.x = pose * model_.links()[l].com;
    k.w = Eigen::Vector3d(av[0], av[1], av[2]);
    k.v = Eigen::Vector3d(lv[0], lv[1], lv[2]) + k.w.cross(k.x - Eigen::Vector3d(p[0], p[1], p[2]));
    motion_known_[l] = 1;
  }
  x = k.x;
  v = k.v;
  w = k.w;
}

void World::step(const double* q_ref) {
  if (params_.servo == Servo::Pd) {
    for (int i = 0; i < model_.n_dof(); ++i) {
      const size_t k = static_cast<size_t>(i);
      dJointID j = joints_[k];
      const double q = dJointGetHingeAngle(j);
      const double dq = dJointGetHingeAngleRate(j);
      double tau = kp_[k] * (q_ref[i] - q) - kd_[k] * dq;
      demanded_torque_[k] = tau;
      const double limit = effort_[k];
      tau = std::min(std::max(tau, -limit), limit);
      applied_torque_[k] = tau;
      dJointAddHingeTorque(j, tau);
    }
  } else {
    // The motor's target velocity carries the joint from q to q_ref in this step
    // (ODE integrates positions with the new velocities: q' = q + dt v'), or, with a
    // time constant longer than the step, a step's share of the way (a finite bandwidth).
    const double inv_dt = params_.high_gain_time_constant > params_.dt ? 1.0 / params_.high_gain_time_constant
                                                                       : 1.0 / params_.dt;
    for (int i = 0; i < model_.n_dof(); ++i) {
      dJointID j = joints_[static_cast<size_t>(i)];
      if (!j) continue;
      double v = (q_ref[i] - dJointGetHingeAngle(j)) * inv_dt;
      if (params_.high_gain_velocity_limit) {
        const double vmax = velocity_[static_cast<size_t>(i)];
        if (vmax > 0) v = std::min(std::max(v, -vmax), vmax);
      }
      dJointSetHingeParam(j, dParamVel, v);
      dVector3 anchor, axis;
      dJointGetHingeAnchor(j, anchor);
      dJointGetHingeAxis(j, axis);
      const dReal* c = dBodyGetPosition(dJointGetBody(j, 0));
      pre_lever_[static_cast<size_t>(i)] = Eigen::Vector3d(anchor[0] - c[0], anchor[1] - c[1], anchor[2] - c[2]);
      pre_axis_[static_cast<size_t>(i)] = Eigen::Vector3d(axis[0], axis[1], axis[2]);
    }
    for (size_t l = 0; l < pre_v_.size(); ++l) {  // usually known from the last step's readback
      pre_pose_[l] = link_pose(static_cast<int>(l));
      link_motion(l, pre_x_[l], pre_v_[l], pre_w_[l]);
    }
    contact_records_.clear();
    contact_feedback_.clear();
  }
  std::fill(ground_contact_.begin(), ground_contact_.end(), 0);
  std::fill(prop_robot_contact_.begin(), prop_robot_contact_.end(), -1);
  dSpaceCollide(space_, this, &World::near_callback);
  forget_kinematics();  // the step changes the state (even when it throws)
  if (params_.stepper == Stepper::QuickStep)
    dWorldQuickStep(world_, params_.dt);
  else
    dWorldStep(world_, params_.dt);
  if (params_.servo == Servo::HighGain) {
    // Torques now, while the contact joints' feedback is valid (they are emptied next).
    subtree_torques(demanded_torque_);
    for (int i = 0; i < model_.n_dof(); ++i) {
      const size_t k = static_cast<size_t>(i);
      applied_torque_[k] = joints_[k] ? hinge_feedback_torque(i) : demanded_torque_[k];
      demanded_torque_[k] = applied_torque_[k];
    }
  }
  dJointGroupEmpty(contacts_);
}

double World::joint_torque(int joint) const { return applied_torque_[static_cast<size_t>(joint)]; }

double World::joint_torque_demand(int joint) const { return demanded_torque_[static_cast<size_t>(joint)]; }

double World::joint_angle(int joint) const {
  dJointID j = joints_[static_cast<size_t>(joint)];
  return j ? dJointGetHingeAngle(j) : weld_angles_[static_cast<size_t>(joint)];
}

Eigen::Isometry3d World::link_pose(int link) const {
  const size_t l = static_cast<size_t>(link);
  if (!pose_known_[l]) {
    kinematics_[l].pose = compute_link_pose(link);
    pose_known_[l] = 1;
  }
  return kinematics_[l].pose;
}

Eigen::Isometry3d World::compute_link_pose(int link) const {
  dBodyID body = bodies_[static_cast<size_t>(link_body_[static_cast<size_t>(link)])];
  const dReal* p = dBodyGetPosition(body);
  const dReal* q = dBodyGetQuaternion(body);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  if (welded_world_) {
    t.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
    return t * link_in_body_[static_cast<size_t>(link)];
  }
  t.translation() = Eigen::Vector3d(p[0], p[1], p[2]) - t.linear() * model_.links()[static_cast<size_t>(link)].com;
  return t;
}

double World::highest_body() const {
  double top = -std::numeric_limits<double>::infinity();
  for (dBodyID body : bodies_) top = std::max(top, static_cast<double>(dBodyGetPosition(body)[2]));
  return top;
}

double World::geom_lowest_z(int g) const {
  const dGeomID geom = geoms_.at(static_cast<size_t>(g));
  const dReal* p = dGeomGetPosition(geom);
  const dReal* r = dGeomGetRotation(geom);  // 3x4, row major: row 2 maps local axes to world z
  dVector3 lengths;
  dGeomBoxGetLengths(geom, lengths);
  const double reach = 0.5 * (std::fabs(r[8]) * lengths[0] + std::fabs(r[9]) * lengths[1] + std::fabs(r[10]) * lengths[2]);
  return static_cast<double>(p[2]) - reach;
}

bool World::state_is_sane(double max_speed, double max_angular_speed) const {
  auto sane = [&](dBodyID body) {
    const dReal* p = dBodyGetPosition(body);
    const dReal* q = dBodyGetQuaternion(body);
    const dReal* v = dBodyGetLinearVel(body);
    const dReal* w = dBodyGetAngularVel(body);
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(p[k]) || std::fabs(p[k]) > 1e3) return false;
    for (int k = 0; k < 4; ++k)
      if (!std::isfinite(q[k])) return false;
    const double speed2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    const double spin2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    return speed2 <= max_speed * max_speed && spin2 <= max_angular_speed * max_angular_speed;
  };
  return std::all_of(bodies_.begin(), bodies_.end(), sane) &&
         std::all_of(prop_bodies_.begin(), prop_bodies_.end(), sane);
}

}  // namespace evohum
