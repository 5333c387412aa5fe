// World: one ODE world holding one robot on a floor, with a servo on every actuated
// joint. Bodies sit at their link's centre of mass with the link's axes; hinge angles
// follow the URDF convention (child relative to parent, about the joint axis).
//
// Two servo modes, as OpenHRP's DynamicsSimulator has:
//  - Servo::Pd (OpenHRP's TORQUE_MODE with a PD controller): an explicit torque
//    kp (q_ref - q) - kd dq, clamped to the joint's effort, added before each step.
//  - Servo::HighGain (OpenHRP's HIGH_GAIN_MODE): the joint follows its reference angle.
//    Each hinge's motor is a velocity constraint, solved with the rest of the body,
//    whose target closes the whole angle error within the step and whose force cap
//    (high_gain_max_torque) is large enough never to bind, unless high_gain_effort_limit
//    sets it to each joint's effort. The free-floating base and
//    the contacts stay dynamic. Joint torques are outputs, read back from ODE's joint
//    feedback.
#pragma once
#include <ode/ode.h>

#include <array>
#include <deque>
#include <string>
#include <limits>
#include <vector>

#include "model.hpp"

namespace evohum {

enum class Servo { Pd, HighGain };

// "pd" / "high_gain" <-> Servo; an unknown name throws std::invalid_argument naming it.
Servo servo_from_name(const std::string& name);
std::string servo_name(Servo servo);

// QuickStep: ODE's iterative solver (SOR, `iterations` sweeps). Dantzig: dWorldStep,
// ODE's direct LCP solver: exact constraints, cost growing with the cube of the rows.
enum class Stepper { QuickStep, Dantzig };
Stepper stepper_from_name(const std::string& name);
std::string stepper_name(Stepper stepper);

// How capped high-gain joints that hold still are welded (PhysicsParams::effort_weld).
enum class EffortWeld { Never, WithinEffort };
EffortWeld effort_weld_from_name(const std::string& name);  // "never" / "within_effort"
std::string effort_weld_name(EffortWeld mode);

// The physics settings of the core, declared once: this table makes PhysicsParams'
// members, the binding's attributes (evohum._core.PhysicsParams) and the list the
// Python PhysicsConfig is built from (PhysicsParams.settings()), in this order, which
// is the order of a configuration's physics table (Python's own settings, such as the
// engine and the settle time, are placed among them there).
//   X(type, name, default, units and meaning)
// An enum setting's type is Servo, Stepper or EffortWeld (its names above); an infinite default
// means "unbounded" and is None in a configuration.
#define EVOHUM_PHYSICS_SETTINGS(X)                                                           \
  X(Servo, servo, Servo::Pd,                                                                 \
    "'pd' (explicit PD torques with the model's gains, clamped to the joint efforts: "      \
    "OpenHRP's torque mode) or 'high_gain' (every joint follows its reference exactly, "     \
    "as an implicit constraint; torques are outputs: OpenHRP's high-gain mode)")             \
  X(Stepper, stepper, Stepper::QuickStep,                                                    \
    "'quickstep' (ODE's iterative solver, `iterations` sweeps) or 'dantzig' (dWorldStep, "  \
    "ODE's direct LCP solver: exact constraints)")                                           \
  X(double, dt, 0.001, "s: the physics step")                                                \
  X(int, iterations, 20, "QuickStep solver iterations")                                      \
  X(double, gravity, 9.81, "m/s^2, pulls along -z")                                          \
  X(double, contact_erp, 0.2, "contact softness: ODE's soft ERP")                            \
  X(double, contact_cfm, 1e-5, "contact softness: ODE's soft CFM")                           \
  X(double, world_erp, 0.2, "joint error reduction (ODE's ERP)")                             \
  X(double, world_cfm, 1e-9, "joint constraint force mixing (ODE's CFM)")                    \
  X(int, max_contacts, 8, "contacts per colliding geom pair")                                \
  X(int, self_collision_min_hops, 3,                                                         \
    "links this many joints apart or more collide with each other; 0: never")                \
  X(double, high_gain_max_torque, 1e3,                                                       \
    "N m: the high-gain joint motors' force cap, large enough never to bind")                \
  X(bool, high_gain_effort_limit, false,                                                     \
    "high-gain: cap each joint's motor at its own effort limit (the model's <limit "         \
    "effort>) instead, a stiff position servo that saturates like the robot's motors; "     \
    "held joints are welded only as effort_weld says (a weld has no force limit)")         \
  X(bool, high_gain_velocity_limit, false,                                                   \
    "high-gain: cap each motor's target speed at its joint's velocity limit (the URDF's "    \
    "<limit velocity>, rad/s; a joint without one is not capped)")                           \
  X(double, high_gain_time_constant, 0.0,                                                    \
    "s, high-gain: the motor's target speed closes the gap to the reference over this "      \
    "time instead of within one step (a servo's finite bandwidth); 0 or at most dt: one "    \
    "step, the exact high-gain servo")                                                       \
  X(EffortWeld, effort_weld, EffortWeld::Never,                                              \
    "with high_gain_effort_limit: 'never' (held joints are not welded: every joint a "       \
    "capped motor, the exact capped solution) or 'within_effort' (a held joint is welded "   \
    "while the torque its weld carries is within its effort; a step in which a weld "       \
    "carries more is undone and taken again with that joint a capped motor, and a hinge is " \
    "welded again after effort_weld_rejoin_steps calm steps at its reference)")             \
  X(int, effort_weld_rejoin_steps, 10,                                                       \
    "effort_weld 'within_effort': the steps in a row a hinge whose reference holds still "  \
    "must end at its reference, with its torque within effort_weld_rejoin_ratio x its "      \
    "effort, before it is welded again")                                                     \
  X(double, effort_weld_rejoin_ratio, 0.9,                                                   \
    "effort_weld 'within_effort': the share of its effort a hinge's torque stays within "   \
    "to be welded again")                                                                    \
  X(double, effort_weld_rejoin_tolerance, 1e-6,                                              \
    "rad, effort_weld 'within_effort': how close to its reference a hinge ends a step to "  \
    "count as at it")                                                                        \
  X(bool, weld_held_joints, true,                                                            \
    "high-gain: a joint whose reference stays at its start angle is welded (its links "      \
    "merged into one body): the same rigid joint, fewer rows to solve")                      \
  X(double, contact_max_correcting_vel, std::numeric_limits<double>::infinity(),             \
    "m/s: the fastest a contact pushes penetrating bodies apart (ODE's contact max "         \
    "correcting velocity; unbounded: ODE's default). A joint driven exactly into the "       \
    "floor makes a penetration that an unbounded correction turns into a kick")              \
  X(double, effort_scale, 1.0,                                                               \
    "every joint's effort (the model's <limit effort>) times this, wherever an effort "      \
    "acts (pd clamps, capped motors, welds within effort, the over-effort count): how "      \
    "strong the motors are, for a study of the strength a behaviour needs")                  \
  X(bool, contacts_reversed, false,                                                          \
    "each colliding pair's contacts enter the solver in reverse order: the same physics, "  \
    "other rows for the LCP, a probe of how far a result depends on the order in which "    \
    "the solver meets statically indeterminate contacts (BENCHMARKS.md)")

struct PhysicsParams {
#define EVOHUM_PHYSICS_MEMBER(type, name, value, doc) type name = value;
  EVOHUM_PHYSICS_SETTINGS(EVOHUM_PHYSICS_MEMBER)
#undef EVOHUM_PHYSICS_MEMBER
  // Coulomb friction (friction pyramid): the robot model's, not a physics setting.
  double mu = 0.8;

  // Whether held joints are welded unconditionally: high-gain servos with welding on and
  // no effort cap (a weld has no force limit).
  bool welds_held_joints() const {
    return servo == Servo::HighGain && weld_held_joints && !high_gain_effort_limit;
  }
  // Whether held joints are welded while their torque is within their effort (see
  // effort_weld): capped high-gain motors with welding on and EffortWeld::WithinEffort.
  bool welds_within_effort() const {
    return servo == Servo::HighGain && weld_held_joints && high_gain_effort_limit &&
           effort_weld == EffortWeld::WithinEffort;
  }
};

// Dynamic state of one body: position (3), quaternion wxyz (4), linear and angular
// velocity (3 + 3), all in the world frame.
using BodyState = std::array<double, 13>;

// A prop: a free rigid body besides the robot (a ball to kick), which collides with the
// floor, the robot and other props and rolls. Its every contact uses its own surface:
// Coulomb friction `friction`, rolling resistance `rolling_friction` (m: the resisting
// torque per unit normal force) and restitution (a bounce, above 0.1 m/s of approach).
enum class PropShape { Sphere, Box };
PropShape prop_shape_from_name(const std::string& name);  // "sphere" / "box"
std::string prop_shape_name(PropShape shape);

struct PropSpec {
  std::string name;
  PropShape shape = PropShape::Sphere;
  double radius = 0.0;                                // m (sphere)
  Eigen::Vector3d size = Eigen::Vector3d::Zero();     // m, full extents along x, y, z (box)
  double mass = 0.0;                                  // kg; a solid of uniform density
  double friction = 0.8;
  double rolling_friction = 0.0;                      // m
  double restitution = 0.0;                           // 0..1
  Eigen::Vector3d position = Eigen::Vector3d::Zero(); // m: its centre as an episode starts, at rest, unrotated
  // Throws std::invalid_argument naming the prop and the bad value.
  void validate() const;
  // Its state at the episode's start (at rest at `position`).
  BodyState initial_state() const;
};

// Every joint's effort as the episode uses it (N m): the model's effort times
// params.effort_scale. The one place the scale is applied: the world, the episode's
// over-effort count and (through the binding) the Python scenario all read it.
std::vector<double> scaled_efforts(const RobotModel& model, const PhysicsParams& params);

class World {
 public:
  // welded (n_dof flags, or empty): joints held rigidly at weld_angles (rad). Their two
  // links become one ODE body (OpenHRP's high-gain joints are rigid, so this is the
  // same physics with fewer constraint rows). Only for Servo::HighGain.
  // props: the free bodies placed in the world besides the robot (PropSpec), at rest at
  // their positions until set_body_states places them.
  World(const RobotModel& model, const PhysicsParams& params, const std::vector<double>& kp,
        const std::vector<double>& kd, const std::vector<char>& welded = {},
        const std::vector<double>& weld_angles = {}, const std::vector<PropSpec>& props = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Place every link by forward kinematics (root pose + joint angles), at rest.
  void set_kinematic_pose(const Eigen::Isometry3d& root_pose, const std::vector<double>& q);
  // Per link (root first), then per prop: the state of its centre of mass. A welded world
  // takes each rigid cluster's state from its first link, so the states must agree with
  // the welds. The props may be left out (n_links states): they stay where they are.
  void set_body_states(const std::vector<BodyState>& states);
  std::vector<BodyState> body_states() const;
  void body_states(std::vector<BodyState>& out) const;  // into out, reusing its storage
  // The ODE bodies' own states (one per rigid cluster, then one per prop), to restore
  // after a blow-up.
  void snapshot(std::vector<BodyState>& out) const;
  void restore(const std::vector<BodyState>& states);

  // One physics step, collisions and QuickStep. Pd: torques towards q_ref (n_dof angles,
  // rad) from the state at the start of the step. HighGain: the joints reach q_ref at
  // the end of the step. After the step, joint_torque() holds what each joint applied.
  void step(const double* q_ref);

  // Torque (N m) joint i applied during the last step, about its axis, on its child
  // link. Pd: the clamped servo torque. HighGain: read back from ODE's joint feedback
  // (motor plus any joint stop).
  double joint_torque(int joint) const;
  // The torque joint i asked for in the last step before any clamping (Pd: the
  // unclamped PD demand; HighGain: joint_torque, since the cap never binds; capped at
  // the efforts, the demand cannot be known and never exceeds the effort).
  double joint_torque_demand(int joint) const;

  // High-gain: the torque of every joint (welded ones too) from the Newton-Euler
  // balance of the subtree it carries: gravity, contact forces and the links' momentum
  // change over the last step. Independent of the joint feedback (tests compare them).
  void subtree_torques(std::vector<double>& out) const;

  double joint_angle(int joint) const;  // rad
  bool is_welded(int joint) const { return joints_[static_cast<size_t>(joint)] == nullptr; }
  Eigen::Isometry3d link_pose(int link) const;  // link frame in the world
  // Per geom (links in order, boxes in order): touched the floor in the last step.
  const std::vector<char>& ground_contact() const { return ground_contact_; }
  int n_geoms() const { return static_cast<int>(geom_link_.size()); }
  // False if any body's state is non-finite or moves faster than the bounds.
  bool state_is_sane(double max_speed, double max_angular_speed) const;
  double highest_body() const;  // m, the highest robot body's centre of mass (props not counted)
  int n_props() const { return static_cast<int>(props_.size()); }
  BodyState prop_state(int prop) const;  // its centre's state (BodyState layout)
  // Per prop: the link of the robot it touched in the last step (the lowest link index
  // among its contacts), or -1.
  const std::vector<int>& prop_robot_contact() const { return prop_robot_contact_; }
  // m: the height of geom g's lowest point above the floor plane (z = 0; negative when
  // it penetrates): a box's centre height less its half extents along the world z axis.
  double geom_lowest_z(int g) const;
  const RobotModel& model() const { return model_; }

 private:
  static void near_callback(void* data, dGeomID a, dGeomID b);
  void collide(dGeomID a, dGeomID b);
  void build_one_body_per_link();
  void build_welded(const std::vector<char>& welded, const std::vector<double>& weld_angles);
  // High-gain: the hinges' motor limits and joint feedback, and what subtree_torques reads.
  void set_up_torque_feedback();
  static BodyState read(dBodyID body);
  static void write(dBodyID body, const BodyState& s);
  double hinge_feedback_torque(int joint) const;
  // A hinge from child to parent at the child's frame (build pose), with the joint's stops.
  dJointID make_hinge(const JointSpec& joint, const Eigen::Isometry3d& child_frame, dBodyID child, dBodyID parent);

  const RobotModel& model_;
  PhysicsParams params_;
  std::vector<double> kp_, kd_, effort_, velocity_;
  std::vector<double> applied_torque_, demanded_torque_;  // Pd: per joint, last step
  std::vector<dJointFeedback> feedback_;                  // HighGain: per joint
  dWorldID world_ = nullptr;
  dSpaceID space_ = nullptr;
  dGeomID floor_ = nullptr;
  dJointGroupID contacts_ = nullptr;
  std::vector<dBodyID> bodies_;           // one per link, or one per rigid cluster (welded)
  std::vector<dJointID> joints_;          // model joint order (actuated, then fixed); null if welded
  bool welded_world_ = false;
  std::vector<int> link_body_;            // link -> index into bodies_
  std::vector<Eigen::Isometry3d> link_in_body_;  // link frame in its body's frame (welded world)
  std::vector<double> weld_angles_;       // per joint: the angle a welded joint is held at
  // Newton-Euler torque readback (high-gain): per-step contact feedback and velocities.
  struct ContactRecord { int link_a, link_b; Eigen::Vector3d pos; };
  std::vector<ContactRecord> contact_records_;
  std::deque<dJointFeedback> contact_feedback_;  // a deque: ODE holds pointers into it
  // Per link, before the last step: CoM position and velocity, rotation, angular
  // velocity (the solver's forces act on the configuration at the start of the step).
  std::vector<Eigen::Vector3d> pre_x_, pre_v_, pre_w_;
  std::vector<Eigen::Isometry3d> pre_pose_;
  std::vector<Eigen::Vector3d> pre_lever_, pre_axis_;  // per hinge: anchor - child CoM, axis
  // Per link, of the current state: its pose and motion, computed on first use and kept
  // until the state changes (a step, set_body_states, restore). A step's torque
  // readback, the episode's observations and the next step's start all read the same
  // state; the cache computes each once, with the same arithmetic (so the same bits).
  struct LinkKinematics { Eigen::Isometry3d pose; Eigen::Vector3d x, v, w; };
  mutable std::vector<LinkKinematics> kinematics_;
  mutable std::vector<char> pose_known_, motion_known_;
  void forget_kinematics();
  Eigen::Isometry3d compute_link_pose(int link) const;
  // Link l's CoM position and velocity and its angular velocity (cached as link_pose).
  void link_motion(size_t l, Eigen::Vector3d& x, Eigen::Vector3d& v, Eigen::Vector3d& w) const;
  std::vector<std::vector<int>> subtree_;       // per joint: the links it carries
  std::vector<int> geom_link_;
  std::vector<dGeomID> geoms_;  // per geom, in geom_link_'s order
  std::vector<char> ground_contact_;
  std::vector<char> link_pairs_collide_;  // n_links x n_links
  std::vector<dContact> contact_buffer_;
  std::vector<PropSpec> props_;
  std::vector<dBodyID> prop_bodies_;
  std::vector<int> prop_robot_contact_;
  void build_props();
};

}  // namespace evohum
