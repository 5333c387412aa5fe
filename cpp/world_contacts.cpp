// The world's props and contacts: the props' bodies and geoms, and the collision
// callback that makes each step's contact joints (floor, robot, props) and records
// what touched what. The rest of the World is in world.cpp, its torque read-back in
// world_torques.cpp.
#include "world.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace evohum {
namespace {

// Geom user data: the floor 0, robot geom g (g + 1), prop p (kPropTag + p).
constexpr uintptr_t kPropTag = uintptr_t(1) << 30;
struct GeomRef {
  int robot = -1;  // robot geom index, or -1
  int prop = -1;   // prop index, or -1 (both -1: the floor)
};
GeomRef geom_ref(dGeomID g) {
  const auto d = reinterpret_cast<uintptr_t>(dGeomGetData(g));
  if (d >= kPropTag) return {-1, static_cast<int>(d - kPropTag)};
  return {static_cast<int>(d) - 1, -1};
}
// A prop contact bounces only above this approach speed (m/s), so a prop at rest settles.
constexpr double kBounceMinSpeed = 0.1;

}  // namespace

PropShape prop_shape_from_name(const std::string& name) {
  if (name == "sphere") return PropShape::Sphere;
  if (name == "box") return PropShape::Box;
  throw std::invalid_argument("unknown prop shape '" + name + "': use 'sphere' or 'box'");
}

std::string prop_shape_name(PropShape shape) { return shape == PropShape::Sphere ? "sphere" : "box"; }

void PropSpec::validate() const {
  const std::string who = "prop '" + name + "': ";
  auto positive = [&](double x, const char* what) {
    if (!(x > 0) || !std::isfinite(x))
      throw std::invalid_argument(who + what + " should be a positive finite number, got " + std::to_string(x));
  };
  if (shape == PropShape::Sphere) {
    positive(radius, "radius (m)");
  } else {
    for (int k = 0; k < 3; ++k) positive(size[k], "each of size (m)");
  }
  positive(mass, "mass (kg)");
  if (!(friction >= 0) || !std::isfinite(friction))
    throw std::invalid_argument(who + "friction should be finite and >= 0, got " + std::to_string(friction));
  if (!(rolling_friction >= 0) || !std::isfinite(rolling_friction))
    throw std::invalid_argument(who + "rolling_friction (m) should be finite and >= 0, got " +
                                std::to_string(rolling_friction));
  if (!(restitution >= 0 && restitution <= 1))
    throw std::invalid_argument(who + "restitution should be in [0, 1], got " + std::to_string(restitution));
  if (!position.allFinite()) throw std::invalid_argument(who + "position should be finite");
}

BodyState PropSpec::initial_state() const {
  return {position.x(), position.y(), position.z(), 1, 0, 0, 0, 0, 0, 0, 0, 0, 0};
}

void World::build_props() {
  for (size_t p = 0; p < props_.size(); ++p) {
    const PropSpec& spec = props_[p];
    spec.validate();
    dBodyID body = dBodyCreate(world_);
    dMass mass;
    dGeomID g;
    if (spec.shape == PropShape::Sphere) {
      dMassSetSphereTotal(&mass, spec.mass, spec.radius);
      g = dCreateSphere(space_, spec.radius);
    } else {
      dMassSetBoxTotal(&mass, spec.mass, spec.size.x(), spec.size.y(), spec.size.z());
      g = dCreateBox(space_, spec.size.x(), spec.size.y(), spec.size.z());
    }
    dBodySetMass(body, &mass);
    dGeomSetBody(g, body);
    dGeomSetData(g, reinterpret_cast<void*>(kPropTag + p));
    write(body, spec.initial_state());
    prop_bodies_.push_back(body);
  }
  prop_robot_contact_.assign(props_.size(), -1);
}

BodyState World::prop_state(int prop) const { return read(prop_bodies_.at(static_cast<size_t>(prop))); }

void World::near_callback(void* data, dGeomID a, dGeomID b) { static_cast<World*>(data)->collide(a, b); }

void World::collide(dGeomID a, dGeomID b) {
  const GeomRef ra = geom_ref(a), rb = geom_ref(b);
  const int ga = ra.robot, gb = rb.robot;
  // The prop whose surface the contact takes (of two props, the first).
  const int prop = ra.prop >= 0 && rb.prop >= 0 ? std::min(ra.prop, rb.prop) : std::max(ra.prop, rb.prop);
  if (prop < 0) {
    if (ga < 0 && gb < 0) return;
    if (ga >= 0 && gb >= 0) {
      const size_t la = static_cast<size_t>(geom_link_[static_cast<size_t>(ga)]);
      const size_t lb = static_cast<size_t>(geom_link_[static_cast<size_t>(gb)]);
      if (!link_pairs_collide_[la * model_.links().size() + lb]) return;
    }
  }
  const int n = dCollide(a, b, static_cast<int>(contact_buffer_.size()), &contact_buffer_[0].geom,
                         sizeof(dContact));
  if (n <= 0) return;
  const bool floor = (ga < 0 && ra.prop < 0) || (gb < 0 && rb.prop < 0);
  if (prop < 0 && ga < 0) ground_contact_[static_cast<size_t>(gb)] = 1;
  if (prop < 0 && gb < 0) ground_contact_[static_cast<size_t>(ga)] = 1;
  if (prop >= 0 && !floor && (ga >= 0 || gb >= 0)) {
    const int link = geom_link_[static_cast<size_t>(ga >= 0 ? ga : gb)];
    int& touched = prop_robot_contact_[static_cast<size_t>(ra.prop >= 0 ? ra.prop : rb.prop)];
    touched = touched < 0 ? link : std::min(touched, link);
  }
  for (int k = 0; k < n; ++k) {
    const int i = params_.contacts_reversed ? n - 1 - k : k;
    dContact& c = contact_buffer_[static_cast<size_t>(i)];
    c.surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
    c.surface.mu = params_.mu;
    c.surface.soft_erp = params_.contact_erp;
    c.surface.soft_cfm = params_.contact_cfm;
    if (prop >= 0) {
      const PropSpec& p = props_[static_cast<size_t>(prop)];
      c.surface.mu = p.friction;
      if (p.rolling_friction > 0) {
        c.surface.mode |= dContactRolling;
        c.surface.rho = c.surface.rho2 = p.rolling_friction;
        c.surface.rhoN = 0;
      }
      if (p.restitution > 0) {
        c.surface.mode |= dContactBounce;
        c.surface.bounce = p.restitution;
        c.surface.bounce_vel = kBounceMinSpeed;
      }
    }
    dJointID j = dJointCreateContact(world_, contacts_, &c);
    dJointAttach(j, dGeomGetBody(a), dGeomGetBody(b));
    if (params_.servo == Servo::HighGain && (ga >= 0 || gb >= 0)) {
      // The robot's side of the contact enters the subtree torques; a prop's or the
      // floor's side is outside the robot.
      contact_feedback_.emplace_back();
      dJointSetFeedback(j, &contact_feedback_.back());
      contact_records_.push_back({ga < 0 ? -1 : geom_link_[static_cast<size_t>(ga)],
                                  gb < 0 ? -1 : geom_link_[static_cast<size_t>(gb)],
                                  Eigen::Vector3d(c.geom.pos[0], c.geom.pos[1], c.geom.pos[2])});
    }
  }
}

}  // namespace evohum
