#include "model.hpp"

#include <Eigen/Eigenvalues>
#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

namespace evohum {
namespace {

// urdfdom reports why a file is bad only through console_bridge; collect those
// messages so the exception can carry them.
class CollectingOutput : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};

Eigen::Isometry3d to_isometry(const urdf::Pose& pose) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() << pose.position.x, pose.position.y, pose.position.z;
  Eigen::Quaterniond q(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  t.linear() = q.normalized().toRotationMatrix();
  return t;
}

// The scale of a robot evohum simulates: sizes, offsets, masses and inertias beyond
// these are a typo or a hostile file, not a robot (HOAP-1: 0.48 m, 6 kg).
constexpr double kMaxLength = 100.0;   // m: every box size, radius and origin coordinate
constexpr double kMaxMass = 1.0e4;     // kg per link
constexpr double kMaxInertia = 1.0e4;  // kg m^2, each principal moment
constexpr double kMaxAngle = 100.0;    // rad: revolute joint limits
constexpr double kMaxRate = 1.0e6;     // N m (effort) and rad/s (velocity) limits
constexpr double kMinInertiaRatio = 1.0e-6;  // smallest / largest principal moment of inertia

// The shortest text that reads back as v (1e-06, 0.017453, 1e+30, nan).
std::string num(double v) {
  for (int precision = 6;; ++precision) {
    std::ostringstream out;
    out.precision(precision);
    out << v;
    if (precision >= 17 || !std::isfinite(v) || std::stod(out.str()) == v) return out.str();
  }
}

// A ModelError "'<file>': <element>: <what> = <value> <why>".
[[noreturn]] void bad(const std::string& where, const std::string& what, double value, const std::string& why) {
  throw ModelError(where + ": " + what + " = " + num(value) + " " + why);
}

void check_length(const std::string& where, const std::string& what, double v, bool positive) {
  if (!std::isfinite(v)) bad(where, what, v, "is not a finite number");
  if (positive && !(v > 0.0)) bad(where, what, v, "should be > 0");
  if (std::fabs(v) > kMaxLength)
    bad(where, what, v, "is outside a robot's scale (|value| <= " + num(kMaxLength) + " m)");
}

void check_pose(const std::string& where, const urdf::Pose& pose) {
  const char* axes[] = {"x", "y", "z"};
  const double xyz[] = {pose.position.x, pose.position.y, pose.position.z};
  for (int i = 0; i < 3; ++i) check_length(where + " <origin>", std::string("xyz ") + axes[i], xyz[i], false);
  const double q[] = {pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z};
  const char* names[] = {"w", "x", "y", "z"};
  double norm = 0.0;
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(q[i]))
      bad(where + " <origin>", std::string("rpy (as quaternion ") + names[i] + ")", q[i],
          "is not a finite number (a nan or inf angle)");
    norm += q[i] * q[i];
  }
  if (!(std::fabs(norm - 1.0) < 1e-6))
    bad(where + " <origin>", "rpy (quaternion norm^2)", norm, "is not 1 (an angle too large to be exact)");
}

void check_geometry(const std::string& where, const urdf::Geometry& g) {
  switch (g.type) {
    case urdf::Geometry::BOX: {
      const auto& d = static_cast<const urdf::Box&>(g).dim;
      check_length(where + " <box>", "size x", d.x, true);
      check_length(where + " <box>", "size y", d.y, true);
      check_length(where + " <box>", "size z", d.z, true);
      break;
    }
    case urdf::Geometry::SPHERE:
      check_length(where + " <sphere>", "radius", static_cast<const urdf::Sphere&>(g).radius, true);
      break;
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(g);
      check_length(where + " <cylinder>", "radius", c.radius, true);
      check_length(where + " <cylinder>", "length", c.length, true);
      break;
    }
    case urdf::Geometry::MESH: {
      const auto& s = static_cast<const urdf::Mesh&>(g).scale;
      check_length(where + " <mesh>", "scale x", s.x, false);
      check_length(where + " <mesh>", "scale y", s.y, false);
      check_length(where + " <mesh>", "scale z", s.z, false);
      break;
    }
  }
}

// Every number of a link: its inertial (mass, inertia, origin) and the origin and
// geometry of each visual and collision element, visual ones included.
void check_link_numbers(const std::string& source, const urdf::Link& link) {
  const std::string where = "'" + source + "': link '" + link.name + "'";
  if (link.inertial) {
    const auto& in = *link.inertial;
    if (!std::isfinite(in.mass) || !(in.mass > 0.0))
      bad(where + " <inertial>", "mass", in.mass, "should be a finite number > 0 kg");
    if (in.mass > kMaxMass)
      bad(where + " <inertial>", "mass", in.mass, "is outside a robot's scale (<= " + num(kMaxMass) + " kg)");
    const std::pair<const char*, double> moments[] = {{"ixx", in.ixx}, {"ixy", in.ixy}, {"ixz", in.ixz},
                                                      {"iyy", in.iyy}, {"iyz", in.iyz}, {"izz", in.izz}};
    for (const auto& [name, v] : moments) {
      if (!std::isfinite(v)) bad(where + " <inertia>", name, v, "is not a finite number");
      if (std::fabs(v) > kMaxInertia)
        bad(where + " <inertia>", name, v, "is outside a robot's scale (|value| <= " + num(kMaxInertia) + " kg m^2)");
    }
    check_pose(where + " <inertial>", in.origin);
  }
  for (size_t c = 0; c < link.collision_array.size(); ++c) {
    const auto& col = *link.collision_array[c];
    const std::string w = where + " <collision" + (col.name.empty() ? " #" + std::to_string(c) : " name='" + col.name + "'") + ">";
    check_pose(w, col.origin);
    if (col.geometry) check_geometry(w, *col.geometry);
  }
  for (size_t v = 0; v < link.visual_array.size(); ++v) {
    const auto& vis = *link.visual_array[v];
    const std::string w = where + " <visual" + (vis.name.empty() ? " #" + std::to_string(v) : " name='" + vis.name + "'") + ">";
    check_pose(w, vis.origin);
    if (vis.geometry) check_geometry(w, *vis.geometry);
  }
}

// Every number of a joint: origin, axis, limits and dynamics.
void check_joint_numbers(const std::string& source, const urdf::Joint& joint) {
  const std::string where = "'" + source + "': joint '" + joint.name + "'";
  check_pose(where, joint.parent_to_joint_origin_transform);
  const std::pair<const char*, double> axis[] = {{"x", joint.axis.x}, {"y", joint.axis.y}, {"z", joint.axis.z}};
  for (const auto& [name, v] : axis)
    if (!std::isfinite(v)) bad(where + " <axis>", std::string("xyz ") + name, v, "is not a finite number");
  if (joint.limits) {
    const auto& l = *joint.limits;
    if (joint.type == urdf::Joint::REVOLUTE) {
      for (const auto& [name, v] : {std::pair<const char*, double>{"lower", l.lower}, {"upper", l.upper}}) {
        if (!std::isfinite(v)) bad(where + " <limit>", name, v, "is not a finite number");
        if (std::fabs(v) > kMaxAngle)
          bad(where + " <limit>", name, v, "is outside a joint's range (|value| <= " + num(kMaxAngle) + " rad)");
      }
    }
    for (const auto& [name, v] : {std::pair<const char*, double>{"effort", l.effort}, {"velocity", l.velocity}}) {
      if (!std::isfinite(v) || v < 0.0) bad(where + " <limit>", name, v, "should be a finite number >= 0");
      if (v > kMaxRate) bad(where + " <limit>", name, v, "is outside a robot's scale (<= " + num(kMaxRate) + ")");
    }
  }
  if (joint.dynamics)
    for (const auto& [name, v] : {std::pair<const char*, double>{"damping", joint.dynamics->damping},
                                  {"friction", joint.dynamics->friction}})
      if (!std::isfinite(v)) bad(where + " <dynamics>", name, v, "is not a finite number");
}

}  // namespace

RobotModel RobotModel::from_urdf_file(const std::string& path,
                                      const std::vector<std::string>& joint_order) {
  std::ifstream file(path);
  if (!file) throw ModelError("cannot open URDF file '" + path + "'");
  std::stringstream buffer;
  buffer << file.rdbuf();
  return from_urdf_string(buffer.str(), joint_order, path);
}

// evohum-size: the URDF read in one pass (parse, link order, joint order, each link's and
// joint's numbers checked as it is copied), each error naming the element it is about.
RobotModel RobotModel::from_urdf_string(const std::string& xml,
                                        const std::vector<std::string>& joint_order,
                                        const std::string& source) {
  urdf::ModelInterfaceSharedPtr urdf_model;
  {
    static std::mutex console_mutex;  // console_bridge's handler is process-wide
    std::lock_guard<std::mutex> lock(console_mutex);
    CollectingOutput output;
    console_bridge::useOutputHandler(&output);
    urdf_model = urdf::parseURDF(xml);
    console_bridge::restorePreviousOutputHandler();
    // urdfdom drops some elements it cannot parse (a <collision> whose origin is nan,
    // an <inertial> whose mass is not a number) with an error message and goes on: any
    // error it reports rejects the file, so nothing is lost without a word.
    if (!urdf_model || !output.messages.empty())
      throw ModelError("'" + source + "' is not a valid URDF: " +
                       (output.messages.empty() ? std::string("urdfdom rejected it")
                                                : output.messages));
  }
  const auto root = urdf_model->getRoot();
  if (!root) throw ModelError("'" + source + "' has no root link");

  RobotModel model;
  std::vector<JointSpec> actuated, fixed;
  std::map<std::string, int> link_ids;

  // Breadth-first from the root: parents before children. urdfdom keeps a link's
  // child joints sorted by name, so the default joint order is deterministic.
  std::vector<std::pair<urdf::LinkConstSharedPtr, urdf::JointConstSharedPtr>> queue{{root, nullptr}};
  std::vector<std::pair<urdf::JointConstSharedPtr, int>> pending_joints;  // joint, child id
  for (size_t head = 0; head < queue.size(); ++head) {
    const auto& [link, via] = queue[head];
    LinkSpec spec;
    spec.name = link->name;
    check_link_numbers(source, *link);
    if (!link->inertial)
      throw ModelError("'" + source + "': link '" + link->name +
                       "' needs an <inertial> with mass > 0 to be simulated");
    const auto& in = *link->inertial;
    const Eigen::Isometry3d inertial_origin = to_isometry(in.origin);
    spec.mass = in.mass;
    spec.com = inertial_origin.translation();
    Eigen::Matrix3d inertia;
    inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    const Eigen::Matrix3d r = inertial_origin.linear();
    spec.inertia = r * inertia * r.transpose();  // into the link axes
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(spec.inertia);
    const auto ev = eig.eigenvalues();
    // ev ascending. A smallest moment a millionth of the largest (a 1 m rod 0.4 mm thick)
    // makes ODE's step unstable: the robot explodes while it settles.
    if (!(ev.minCoeff() > 0.0) || !spec.inertia.allFinite() ||
        ev(0) + ev(1) < ev(2) * (1 - 1e-9) || ev(0) < kMinInertiaRatio * ev(2))
      throw ModelError("'" + source + "': link '" + link->name +
                       "' <inertia> has an inertia that is not positive definite, violates the "
                       "triangle inequality or is degenerate (smallest moment < " + num(kMinInertiaRatio) +
                       " x the largest; principal moments " + num(ev(0)) + ", " + num(ev(1)) + ", " +
                       num(ev(2)) + " kg m^2)");
    for (size_t c = 0; c < link->collision_array.size(); ++c) {
      const auto& col = link->collision_array[c];
      if (!col->geometry) continue;
      if (col->geometry->type != urdf::Geometry::BOX)
        throw ModelError("'" + source + "': link '" + link->name +
                         "' has a collision geometry that is not a box; evohum simulates boxes only");
      const auto* box = static_cast<const urdf::Box*>(col->geometry.get());
      Box b;
      b.name = col->name.empty() ? link->name + "/" + std::to_string(c) : col->name;
      b.size << box->dim.x, box->dim.y, box->dim.z;
      if (!(b.size.minCoeff() > 0.0))
        throw ModelError("'" + source + "': collision box '" + b.name + "' of link '" +
                         link->name + "' has a non-positive size");
      b.origin = to_isometry(col->origin);
      spec.boxes.push_back(b);
    }
    const int id = static_cast<int>(model.links_.size());
    link_ids[link->name] = id;
    model.links_.push_back(spec);
    if (via) pending_joints.push_back({via, id});
    for (const auto& joint : link->child_joints) {
      const auto child = urdf_model->getLink(joint->child_link_name);
      if (!child) throw ModelError("'" + source + "': joint '" + joint->name + "' has no child link");
      queue.push_back({child, joint});
    }
  }

  // A joint whose child is an ancestor makes a loop that urdfdom does not see: the links
  // on it are not reached from the root. Every link must be.
  if (model.links_.size() != urdf_model->links_.size()) {
    std::string stray;
    for (const auto& [name, link] : urdf_model->links_)
      if (!link_ids.count(name)) { stray = name; break; }
    throw ModelError("'" + source + "': link '" + stray + "' is not reached from the root link '" + root->name +
                     "' (the link tree has a loop: a joint's child is one of its ancestors)");
  }

  // Depth-first order of actuated joints, the default when no order is given.
  std::vector<std::string> dfs_names;
  std::function<void(const urdf::LinkConstSharedPtr&)> dfs = [&](const urdf::LinkConstSharedPtr& l) {
    for (const auto& j : l->child_joints) {
      if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS)
        dfs_names.push_back(j->name);
      dfs(urdf_model->getLink(j->child_link_name));
    }
  };
  dfs(root);

  std::map<std::string, JointSpec> by_name;
  for (const auto& [joint, child_id] : pending_joints) {
    check_joint_numbers(source, *joint);
    JointSpec j;
    j.name = joint->name;
    j.parent = link_ids.at(joint->parent_link_name);
    j.child = child_id;
    j.origin = to_isometry(joint->parent_to_joint_origin_transform);
    switch (joint->type) {
      case urdf::Joint::REVOLUTE: j.type = JointType::Revolute; break;
      case urdf::Joint::CONTINUOUS: j.type = JointType::Continuous; break;
      case urdf::Joint::FIXED: j.type = JointType::Fixed; break;
      default:
        throw ModelError("'" + source + "': joint '" + joint->name +
                         "' is not revolute, continuous or fixed; evohum cannot simulate it");
    }
    if (j.type != JointType::Fixed) {
      j.axis << joint->axis.x, joint->axis.y, joint->axis.z;
      if (!(j.axis.norm() > 1e-9))
        throw ModelError("'" + source + "': joint '" + joint->name + "' <axis> has a zero axis (xyz = " +
                         num(joint->axis.x) + " " + num(joint->axis.y) + " " + num(joint->axis.z) + ")");
      j.axis.normalize();
      const bool has_limits = static_cast<bool>(joint->limits);
      if (j.type == JointType::Revolute) {
        if (!has_limits)
          throw ModelError("'" + source + "': revolute joint '" + joint->name + "' needs <limit>");
        j.lower = joint->limits->lower;
        j.upper = joint->limits->upper;
        if (!(j.lower <= j.upper))
          throw ModelError("'" + source + "': joint '" + joint->name + "' <limit> has lower > upper (lower = " +
                           num(j.lower) + ", upper = " + num(j.upper) + ")");
      } else {
        j.lower = -INFINITY;
        j.upper = INFINITY;
      }
      j.effort = has_limits ? joint->limits->effort : 0.0;
      j.velocity = has_limits ? joint->limits->velocity : 0.0;
      if (!(j.effort > 0.0))
        throw ModelError("'" + source + "': joint '" + joint->name +
                         "' needs <limit effort=...> > 0 (the servo clamps its torque to it)");
    }
    by_name[j.name] = j;
  }

  const std::vector<std::string>& order = joint_order.empty() ? dfs_names : joint_order;
  std::set<std::string> used;
  for (const auto& name : order) {
    auto it = by_name.find(name);
    if (it == by_name.end())
      throw ModelError("'" + source + "': joint_order names '" + name + "', which the URDF does not have");
    if (it->second.type == JointType::Fixed)
      throw ModelError("'" + source + "': joint_order names the fixed joint '" + name + "'");
    if (!used.insert(name).second)
      throw ModelError("'" + source + "': joint_order names '" + name + "' twice");
    model.joints_.push_back(it->second);
  }
  for (const auto& name : dfs_names)
    if (!used.count(name))
      throw ModelError("'" + source + "': joint_order leaves out the actuated joint '" + name + "'");
  model.n_dof_ = static_cast<int>(model.joints_.size());
  for (const auto& [name, j] : by_name)
    if (j.type == JointType::Fixed) model.joints_.push_back(j);
  for (size_t i = 0; i < model.joints_.size(); ++i)
    model.links_[static_cast<size_t>(model.joints_[i].child)].parent_joint = static_cast<int>(i);
  return model;
}

double RobotModel::total_mass() const {
  double m = 0.0;
  for (const auto& l : links_) m += l.mass;
  return m;
}

int RobotModel::link_index(const std::string& name) const {
  for (size_t i = 0; i < links_.size(); ++i)
    if (links_[i].name == name) return static_cast<int>(i);
  return -1;
}

int RobotModel::joint_index(const std::string& name) const {
  for (size_t i = 0; i < joints_.size(); ++i)
    if (joints_[i].name == name) return static_cast<int>(i);
  return -1;
}

std::vector<Eigen::Isometry3d> RobotModel::forward_kinematics(const Eigen::Isometry3d& root_pose,
                                                              const std::vector<double>& q) const {
  if (static_cast<int>(q.size()) != n_dof_)
    throw std::invalid_argument("q.size should be " + std::to_string(n_dof_) + ", got " +
                                std::to_string(q.size()));
  std::vector<Eigen::Isometry3d> frames(links_.size(), Eigen::Isometry3d::Identity());
  frames[0] = root_pose;
  for (size_t i = 1; i < links_.size(); ++i) {  // parents come first
    const auto& joint = joints_[static_cast<size_t>(links_[i].parent_joint)];
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    const int ji = links_[i].parent_joint;
    if (ji < n_dof_) motion.linear() = Eigen::AngleAxisd(q[static_cast<size_t>(ji)], joint.axis).toRotationMatrix();
    frames[i] = frames[static_cast<size_t>(joint.parent)] * joint.origin * motion;
  }
  return frames;
}

}  // namespace evohum
