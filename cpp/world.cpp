#include "world.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "ode_errors.hpp"

namespace evohum {
namespace {

// Geoms carry (index + 1) as user data; the floor carries 0.
int geom_id(dGeomID g) { return static_cast<int>(reinterpret_cast<uintptr_t>(dGeomGetData(g))) - 1; }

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

World::World(const RobotModel& model, const PhysicsParams& params, const std::vector<double>& kp,
             const std::vector<double>& kd)
    : model_(model), params_(params), kp_(kp), kd_(kd) {
  ensure_ode_initialised();
  const int n_dof = model.n_dof();
  if (static_cast<int>(kp.size()) != n_dof || static_cast<int>(kd.size()) != n_dof)
    throw std::invalid_argument("kp.size and kd.size should be " + std::to_string(n_dof));
  world_ = dWorldCreate();
  space_ = dSimpleSpaceCreate(nullptr);
  contacts_ = dJointGroupCreate(0);
  dWorldSetGravity(world_, 0, 0, -params.gravity);
  dWorldSetERP(world_, params.world_erp);
  dWorldSetCFM(world_, params.world_cfm);
  dWorldSetQuickStepNumIterations(world_, params.iterations);
  dWorldSetAutoDisableFlag(world_, 0);
  floor_ = dCreatePlane(space_, 0, 0, 1, 0);
  dGeomSetData(floor_, nullptr);

  // Build at the zero pose: hinge angles are measured from the pose at attachment.
  const auto frames = model.forward_kinematics(Eigen::Isometry3d::Identity(),
                                               std::vector<double>(static_cast<size_t>(n_dof), 0.0));
  const auto& links = model.links();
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
    for (const auto& box : link.boxes) {
      dGeomID g = dCreateBox(space_, box.size.x(), box.size.y(), box.size.z());
      dGeomSetBody(g, body);
      const Eigen::Vector3d offset = box.origin.translation() - link.com;
      dGeomSetOffsetPosition(g, offset.x(), offset.y(), offset.z());
      dMatrix3 gr;
      to_ode(box.origin.linear(), gr);
      dGeomSetOffsetRotation(g, gr);
      geom_link_.push_back(static_cast<int>(i));
      dGeomSetData(g, reinterpret_cast<void*>(static_cast<uintptr_t>(geom_link_.size())));
    }
  }
  ground_contact_.assign(geom_link_.size(), 0);

  for (const auto& joint : model.joints()) {
    const auto& child = frames[static_cast<size_t>(joint.child)];
    dBodyID c = bodies_[static_cast<size_t>(joint.child)];
    dBodyID p = bodies_[static_cast<size_t>(joint.parent)];
    dJointID j;
    if (joint.type == JointType::Fixed) {
      j = dJointCreateFixed(world_, nullptr);
      dJointAttach(j, c, p);
      dJointSetFixed(j);
    } else {
      j = dJointCreateHinge(world_, nullptr);
      dJointAttach(j, c, p);  // body1 = child: ODE's angle is body1 relative to body2
      const Eigen::Vector3d anchor = child.translation();
      const Eigen::Vector3d axis = child.linear() * joint.axis;
      dJointSetHingeAnchor(j, anchor.x(), anchor.y(), anchor.z());
      dJointSetHingeAxis(j, axis.x(), axis.y(), axis.z());
      if (joint.type == JointType::Revolute) {
        // ODE's stops must lie in [-pi, pi].
        dJointSetHingeParam(j, dParamLoStop, std::max(joint.lower, -M_PI));
        dJointSetHingeParam(j, dParamHiStop, std::min(joint.upper, M_PI));
      }
    }
    joints_.push_back(j);
  }
  for (int i = 0; i < n_dof; ++i) effort_.push_back(model.joints()[static_cast<size_t>(i)].effort);

  const size_t n_links = links.size();
  link_pairs_collide_.assign(n_links * n_links, 0);
  if (params.self_collision_min_hops > 0)
    for (size_t a = 0; a < n_links; ++a)
      for (size_t b = 0; b < n_links; ++b)
        link_pairs_collide_[a * n_links + b] =
            a != b && tree_distance(model, static_cast<int>(a), static_cast<int>(b)) >=
                          params.self_collision_min_hops;
  contact_buffer_.resize(static_cast<size_t>(std::max(1, params.max_contacts)));
}

World::~World() {
  if (contacts_) dJointGroupDestroy(contacts_);
  if (space_) dSpaceDestroy(space_);  // destroys its geoms
  if (world_) dWorldDestroy(world_);  // destroys bodies and joints
}

void World::set_kinematic_pose(const Eigen::Isometry3d& root_pose, const std::vector<double>& q) {
  const auto frames = model_.forward_kinematics(root_pose, q);
  std::vector<BodyState> states(bodies_.size());
  for (size_t i = 0; i < bodies_.size(); ++i) {
    const Eigen::Vector3d p = frames[i] * model_.links()[i].com;
    const Eigen::Quaterniond r(frames[i].linear());
    states[i] = {p.x(), p.y(), p.z(), r.w(), r.x(), r.y(), r.z(), 0, 0, 0, 0, 0, 0};
  }
  set_body_states(states);
}

void World::set_body_states(const std::vector<BodyState>& states) {
  if (states.size() != bodies_.size())
    throw std::invalid_argument("states.size should be " + std::to_string(bodies_.size()) +
                                ", got " + std::to_string(states.size()));
  for (size_t i = 0; i < bodies_.size(); ++i) {
    const auto& s = states[i];
    dBodySetPosition(bodies_[i], s[0], s[1], s[2]);
    const dQuaternion q{s[3], s[4], s[5], s[6]};
    dBodySetQuaternion(bodies_[i], q);
    dBodySetLinearVel(bodies_[i], s[7], s[8], s[9]);
    dBodySetAngularVel(bodies_[i], s[10], s[11], s[12]);
  }
}

std::vector<BodyState> World::body_states() const {
  std::vector<BodyState> states;
  body_states(states);
  return states;
}

void World::body_states(std::vector<BodyState>& states) const {
  states.resize(bodies_.size());
  for (size_t i = 0; i < bodies_.size(); ++i) {
    const dReal* p = dBodyGetPosition(bodies_[i]);
    const dReal* q = dBodyGetQuaternion(bodies_[i]);
    const dReal* v = dBodyGetLinearVel(bodies_[i]);
    const dReal* w = dBodyGetAngularVel(bodies_[i]);
    states[i] = {p[0], p[1], p[2], q[0], q[1], q[2], q[3], v[0], v[1], v[2], w[0], w[1], w[2]};
  }
}

void World::push_root(const Eigen::Vector3d& force) {
  dBodyAddForce(bodies_[0], force.x(), force.y(), force.z());
}

void World::step(const double* q_ref) {
  for (int i = 0; i < model_.n_dof(); ++i) {
    dJointID j = joints_[static_cast<size_t>(i)];
    const double q = dJointGetHingeAngle(j);
    const double dq = dJointGetHingeAngleRate(j);
    double tau = kp_[static_cast<size_t>(i)] * (q_ref[i] - q) - kd_[static_cast<size_t>(i)] * dq;
    const double limit = effort_[static_cast<size_t>(i)];
    tau = std::min(std::max(tau, -limit), limit);
    dJointAddHingeTorque(j, tau);
  }
  std::fill(ground_contact_.begin(), ground_contact_.end(), 0);
  dSpaceCollide(space_, this, &World::near_callback);
  dWorldQuickStep(world_, params_.dt);
  dJointGroupEmpty(contacts_);
}

void World::near_callback(void* data, dGeomID a, dGeomID b) { static_cast<World*>(data)->collide(a, b); }

void World::collide(dGeomID a, dGeomID b) {
  const int ga = geom_id(a), gb = geom_id(b);
  if (ga < 0 && gb < 0) return;
  if (ga >= 0 && gb >= 0) {
    const size_t la = static_cast<size_t>(geom_link_[static_cast<size_t>(ga)]);
    const size_t lb = static_cast<size_t>(geom_link_[static_cast<size_t>(gb)]);
    if (!link_pairs_collide_[la * bodies_.size() + lb]) return;
  }
  const int n = dCollide(a, b, static_cast<int>(contact_buffer_.size()), &contact_buffer_[0].geom,
                         sizeof(dContact));
  if (n <= 0) return;
  if (ga < 0) ground_contact_[static_cast<size_t>(gb)] = 1;
  if (gb < 0) ground_contact_[static_cast<size_t>(ga)] = 1;
  for (int i = 0; i < n; ++i) {
    dContact& c = contact_buffer_[static_cast<size_t>(i)];
    c.surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
    c.surface.mu = params_.mu;
    c.surface.soft_erp = params_.contact_erp;
    c.surface.soft_cfm = params_.contact_cfm;
    dJointID j = dJointCreateContact(world_, contacts_, &c);
    dJointAttach(j, dGeomGetBody(a), dGeomGetBody(b));
  }
}

double World::joint_angle(int joint) const { return dJointGetHingeAngle(joints_[static_cast<size_t>(joint)]); }
double World::joint_rate(int joint) const { return dJointGetHingeAngleRate(joints_[static_cast<size_t>(joint)]); }

Eigen::Isometry3d World::link_pose(int link) const {
  dBodyID body = bodies_[static_cast<size_t>(link)];
  const dReal* p = dBodyGetPosition(body);
  const dReal* q = dBodyGetQuaternion(body);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(p[0], p[1], p[2]) - t.linear() * model_.links()[static_cast<size_t>(link)].com;
  return t;
}

bool World::state_is_sane(double max_speed, double max_angular_speed) const {
  for (dBodyID body : bodies_) {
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
    if (!(speed2 <= max_speed * max_speed) || !(spin2 <= max_angular_speed * max_angular_speed)) return false;
  }
  return true;
}

}  // namespace evohum
