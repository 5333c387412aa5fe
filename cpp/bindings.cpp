// pybind11 bindings: the private module evohum._core. Only conversion lives here:
// numpy in, numpy out, whole batches simulated with the GIL released.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <mutex>
#include <type_traits>
#include <vector>

#include "decoder.hpp"
#include "episode.hpp"
#include "model.hpp"
#include "ode_errors.hpp"
#include "outcome.hpp"

namespace py = pybind11;
using namespace evohum;

namespace {

using IntArray = py::array_t<int64_t, py::array::c_style | py::array::forcecast>;
using FloatArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// ODE keeps process-wide state (the QuickStep random seed); one episode at a time.
std::mutex& ode_mutex() {
  static std::mutex m;
  return m;
}

template <typename T>
py::array_t<T> to_numpy(const std::vector<T>& v, std::vector<py::ssize_t> shape) {
  py::array_t<T> a(shape);
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

Eigen::Isometry3d pose_from(const FloatArray& pose) {
  if (pose.ndim() != 1 || pose.shape(0) != 7)
    throw std::invalid_argument("pose.shape should be (7,), got ndim " + std::to_string(pose.ndim()));
  const double* p = pose.data();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() << p[0], p[1], p[2];
  Eigen::Quaterniond q(p[3], p[4], p[5], p[6]);
  if (!(q.norm() > 0)) throw std::invalid_argument("pose quaternion must be non-zero");
  t.linear() = q.normalized().toRotationMatrix();
  return t;
}

void pose_to(const Eigen::Isometry3d& t, double* out) {
  const Eigen::Quaterniond q(t.linear());
  out[0] = t.translation().x(); out[1] = t.translation().y(); out[2] = t.translation().z();
  out[3] = q.w(); out[4] = q.x(); out[5] = q.y(); out[6] = q.z();
}

py::dict pack_results(const std::vector<EpisodeResult>& results, const Simulator& sim, size_t n_points,
                      size_t n_props) {
  const auto E = static_cast<py::ssize_t>(results.size());
  const auto P = static_cast<py::ssize_t>(n_points);
  const auto K = static_cast<py::ssize_t>(n_props);
  const auto B = static_cast<py::ssize_t>(sim.model().links().size());
  const auto D = static_cast<py::ssize_t>(sim.model().n_dof());
  const auto G = static_cast<py::ssize_t>(sim.n_geoms());
  py::array_t<int64_t> steps(E), fall_step(E), flight(E);
  py::array_t<double> elapsed(E), tilt(E), wall(E);
  py::array_t<bool> fell(E), unstable(E);
  py::array_t<double> final_points({E, P, py::ssize_t(3)}), min_z({E, P}), max_z({E, P});
  py::array_t<double> final_links({E, B, py::ssize_t(7)}), final_q({E, D});
  py::array_t<bool> contact({E, G});
  py::array_t<double> peak_torque({E, D});
  py::array_t<int64_t> over_effort({E, D});
  py::array_t<double> final_props({E, K, py::ssize_t(7)}), prop_peak_speed({E, K});
  py::array_t<int64_t> prop_contact_step({E, K}), prop_contact_link({E, K});
  py::list reasons, recordings;
  for (py::ssize_t e = 0; e < E; ++e) {
    const auto& r = results[static_cast<size_t>(e)];
    steps.mutable_at(e) = r.steps;
    fall_step.mutable_at(e) = r.fall_step;
    flight.mutable_at(e) = r.longest_flight_steps;
    elapsed.mutable_at(e) = r.elapsed;
    wall.mutable_at(e) = r.wall_seconds;
    tilt.mutable_at(e) = r.max_torso_tilt;
    fell.mutable_at(e) = r.fell;
    unstable.mutable_at(e) = r.unstable;
    std::copy(r.final_points.begin(), r.final_points.end(), final_points.mutable_data(e));
    std::copy(r.min_point_z.begin(), r.min_point_z.end(), min_z.mutable_data(e));
    std::copy(r.max_point_z.begin(), r.max_point_z.end(), max_z.mutable_data(e));
    std::copy(r.final_links.begin(), r.final_links.end(), final_links.mutable_data(e));
    std::copy(r.final_q.begin(), r.final_q.end(), final_q.mutable_data(e));
    std::copy(r.peak_torque.begin(), r.peak_torque.end(), peak_torque.mutable_data(e));
    std::copy(r.over_effort_steps.begin(), r.over_effort_steps.end(), over_effort.mutable_data(e));
    for (py::ssize_t g = 0; g < G; ++g) contact.mutable_at(e, g) = r.final_ground_contact[static_cast<size_t>(g)] != 0;
    std::copy(r.final_props.begin(), r.final_props.end(), final_props.mutable_data(e));
    std::copy(r.prop_peak_speed.begin(), r.prop_peak_speed.end(), prop_peak_speed.mutable_data(e));
    for (py::ssize_t k = 0; k < K; ++k) {
      prop_contact_step.mutable_at(e, k) = r.prop_first_contact_step[static_cast<size_t>(k)];
      prop_contact_link.mutable_at(e, k) = r.prop_first_contact_link[static_cast<size_t>(k)];
    }
    reasons.append(r.unstable_reason);
    if (r.recording.frames > 0) {
      const auto F = static_cast<py::ssize_t>(r.recording.frames);
      py::dict rec;
      rec["time"] = to_numpy(r.recording.time, {F});
      rec["q"] = to_numpy(r.recording.q, {F, D});
      rec["points"] = to_numpy(r.recording.points, {F, P, py::ssize_t(3)});
      rec["links"] = to_numpy(r.recording.links, {F, B, py::ssize_t(7)});
      rec["torque"] = to_numpy(r.recording.torque, {F, D});
      rec["props"] = to_numpy(r.recording.props, {F, K, py::ssize_t(7)});
      recordings.append(rec);
    } else {
      recordings.append(py::none());
    }
  }
  py::dict out;
  out["steps"] = steps; out["elapsed"] = elapsed; out["fell"] = fell; out["fall_step"] = fall_step;
  out["unstable"] = unstable; out["unstable_reason"] = reasons; out["max_torso_tilt"] = tilt; out["wall_seconds"] = wall;
  out["final_points"] = final_points; out["min_point_z"] = min_z; out["max_point_z"] = max_z;
  out["final_links"] = final_links; out["final_q"] = final_q; out["final_ground_contact"] = contact;
  out["peak_torque"] = peak_torque; out["over_effort_steps"] = over_effort; out["longest_flight_steps"] = flight;
  out["final_props"] = final_props; out["prop_peak_speed"] = prop_peak_speed;
  out["prop_first_contact_step"] = prop_contact_step; out["prop_first_contact_link"] = prop_contact_link;
  out["recordings"] = recordings;
  return out;
}

// (joints, signs, offsets, speed) per group; speed 0: the episode's.
using GroupTuple = std::tuple<std::vector<int>, std::vector<double>, std::vector<double>, double>;

std::vector<JointGroup> groups_from(const std::vector<GroupTuple>& spec) {
  std::vector<JointGroup> groups;
  for (const auto& [joints, signs, offsets, speed] : spec) groups.push_back({joints, signs, offsets, speed});
  return groups;
}

}  // namespace

// The enum settings' names, for the binding and settings().
template <typename E>
struct EnumNames;
template <>
struct EnumNames<Servo> {
  static std::string name(Servo v) { return servo_name(v); }
  static Servo from(const std::string& s) { return servo_from_name(s); }
  static std::vector<Servo> all() { return {Servo::Pd, Servo::HighGain}; }
};
template <>
struct EnumNames<Stepper> {
  static std::string name(Stepper v) { return stepper_name(v); }
  static Stepper from(const std::string& s) { return stepper_from_name(s); }
  static std::vector<Stepper> all() { return {Stepper::QuickStep, Stepper::Dantzig}; }
};
template <>
struct EnumNames<EffortWeld> {
  static std::string name(EffortWeld v) { return effort_weld_name(v); }
  static EffortWeld from(const std::string& s) { return effort_weld_from_name(s); }
  static std::vector<EffortWeld> all() { return {EffortWeld::Never, EffortWeld::WithinEffort}; }
};

// One physics setting on the binding: a number or flag as itself, an enum as its name.
template <typename T>
void bind_setting(py::class_<PhysicsParams>& cls, const char* name, T PhysicsParams::*member, const char* doc) {
  if constexpr (std::is_enum_v<T>) {
    cls.def_property(name, [member](const PhysicsParams& p) { return EnumNames<T>::name(p.*member); },
                     [member](PhysicsParams& p, const std::string& v) { p.*member = EnumNames<T>::from(v); }, doc);
  } else {
    cls.def_readwrite(name, member, doc);
  }
}
template <typename T>
py::object setting_value(const T& v) {
  if constexpr (std::is_enum_v<T>) return py::cast(EnumNames<T>::name(v));
  else return py::cast(v);
}
template <typename T>
py::object setting_choices() {
  if constexpr (std::is_enum_v<T>) {
    py::list names;
    for (T v : EnumNames<T>::all()) names.append(EnumNames<T>::name(v));
    return py::tuple(names);
  } else {
    return py::none();
  }
}

// The outcome rules of outcome.hpp over a chunk of c steps, for the MuJoCo engine,
// which rolls its episodes out in chunks (physics/engines/mujoco.py).
py::array_t<double> torso_tilt_chunk(const FloatArray& up_z) {
  if (up_z.ndim() != 1) throw std::invalid_argument("up_z should be (steps,)");
  py::array_t<double> out(up_z.shape(0));
  for (py::ssize_t i = 0; i < up_z.shape(0); ++i) out.mutable_data()[i] = outcome::torso_tilt(up_z.data()[i]);
  return out;
}

using BoolArray = py::array_t<bool, py::array::c_style | py::array::forcecast>;

py::array_t<bool> fall_mask_chunk(const FloatArray& tilt, const BoolArray& contact, const FloatArray& lowest_z,
                                  const std::vector<bool>& fall_flags, double max_torso_tilt, double fall_clearance) {
  const std::vector<char> fall_geoms(fall_flags.begin(), fall_flags.end());
  const py::ssize_t c = tilt.shape(0), g = static_cast<py::ssize_t>(fall_geoms.size());
  if (tilt.ndim() != 1 || contact.ndim() != 2 || contact.shape(0) != c || contact.shape(1) != g)
    throw std::invalid_argument("tilt should be (steps,) and contact (steps, geoms) with one column per fall flag");
  if (fall_clearance > 0 && (lowest_z.ndim() != 2 || lowest_z.shape(0) != c || lowest_z.shape(1) != g))
    throw std::invalid_argument("with a fall clearance, lowest_z should be (steps, geoms)");
  py::array_t<bool> out(c);
  for (py::ssize_t i = 0; i < c; ++i) {
    const bool* touch = contact.data() + i * g;
    const double* lowest = fall_clearance > 0 ? lowest_z.data() + i * g : nullptr;
    out.mutable_data()[i] = outcome::is_fall(
        tilt.data()[i], max_torso_tilt, fall_geoms, fall_clearance, [&](size_t k) { return touch[k]; },
        [&](size_t k) { return lowest[k]; });
  }
  return out;
}

py::array_t<int64_t> flight_runs_chunk(const BoolArray& airborne, int64_t run) {
  if (airborne.ndim() != 1) throw std::invalid_argument("airborne should be (steps,)");
  py::array_t<int64_t> out(airborne.shape(0));
  for (py::ssize_t i = 0; i < airborne.shape(0); ++i)
    out.mutable_data()[i] = run = outcome::flight_run_after(run, airborne.data()[i]);
  return out;
}

// evohum-size: the binding table, one declaration per bound name, in the one module body
// pybind11 gives it.
PYBIND11_MODULE(_core, m) {
  m.doc() = "evohum's C++ physics core (ODE). Private: use the evohum package.";
  ensure_ode_initialised();

  py::register_exception<ModelError>(m, "ModelError", PyExc_ValueError);
  py::register_exception<OdeError>(m, "OdeError", PyExc_RuntimeError);

  m.def("ode_version", &ode_version);
  m.def("ode_configuration", &ode_configuration);
  m.def("_trigger_ode_debug_error", &trigger_ode_debug_error,
        "Raise an error through ODE's own debug handler (tests the handler).");

  m.def("torso_tilt", &torso_tilt_chunk, py::arg("up_z"),
        "The torso's tilt (rad) after each step from its z axis's z component (steps,): outcome.hpp's rule.");
  m.def("fall_mask", &fall_mask_chunk, py::arg("tilt"), py::arg("contact"), py::arg("lowest_z"),
        py::arg("fall_geoms"), py::arg("max_torso_tilt"), py::arg("fall_clearance"),
        "Whether each step's state is a fall (steps,): outcome.hpp's rule. contact, lowest_z: (steps, geoms).");
  m.def("flight_runs", &flight_runs_chunk, py::arg("airborne"), py::arg("run"),
        "The flight run after each step (steps,), from the run before the first: outcome.hpp's rule.");
  m.def("scaled_efforts", &scaled_efforts, py::arg("model"), py::arg("physics"),
        "Every joint's effort (N m) as an episode uses it: the model's times physics.effort_scale.");

  m.def(
      "decode_chromosome",
      [](IntArray times, IntArray types, int64_t n_slots, int64_t steps_per_slot, double dt, double speed,
         double q0, double lower, double upper) {
        if (times.ndim() != 1 || types.ndim() != 1)
          throw std::invalid_argument("times and types must be 1-D arrays");
        DecodeParams p{n_slots, steps_per_slot, dt, speed, q0, lower, upper};
        validate_chromosome(times.data(), types.data(), times.shape(0), types.shape(0), p);
        auto q = decode_chromosome(times.data(), types.data(), times.shape(0), p);
        return to_numpy(q, {static_cast<py::ssize_t>(q.size())});
      },
      py::arg("times"), py::arg("types"), py::arg("n_slots"), py::arg("steps_per_slot"), py::arg("dt"),
      py::arg("speed"), py::arg("q0"), py::arg("lower"), py::arg("upper"));

  // The one genome-to-reference function every engine's servos are driven by.
  m.def(
      "genome_to_reference",
      [](const RobotModel& model, const std::vector<double>& standby, IntArray genome,
         const std::vector<GroupTuple>& groups, int64_t n_slots, int64_t steps_per_slot, double dt, double speed, int64_t hold_steps) {
        const auto gs = groups_from(groups);
        validate_groups(model, gs);
        if (genome.ndim() != 3 || genome.shape(0) != static_cast<py::ssize_t>(gs.size()) || genome.shape(2) != 2)
          throw std::invalid_argument("genome.shape should be (" + std::to_string(gs.size()) + ", L, 2)");
        std::vector<double> refs;
        const int64_t n = genome_to_reference(model, standby, genome.data(), genome.shape(1), gs, n_slots,
                                              steps_per_slot, dt, speed, refs, hold_steps);
        return to_numpy(refs, {static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(model.n_dof())});
      },
      py::arg("model"), py::arg("standby"), py::arg("genome"), py::arg("groups"), py::arg("n_slots"),
      py::arg("steps_per_slot"), py::arg("dt"), py::arg("speed"), py::arg("hold_steps") = 0);

  py::class_<RobotModel>(m, "RobotModel")
      .def_static("from_urdf_string", &RobotModel::from_urdf_string, py::arg("xml"),
                  py::arg("joint_order") = std::vector<std::string>{}, py::arg("source_name") = "<string>")
      .def_property_readonly("n_dof", &RobotModel::n_dof)
      .def_property_readonly("total_mass", &RobotModel::total_mass)
      .def_property_readonly("link_names", [](const RobotModel& mdl) {
        std::vector<std::string> names;
        for (const auto& l : mdl.links()) names.push_back(l.name);
        return names;
      })
      .def_property_readonly("link_masses", [](const RobotModel& mdl) {
        std::vector<double> v;
        for (const auto& l : mdl.links()) v.push_back(l.mass);
        return to_numpy(v, {static_cast<py::ssize_t>(v.size())});
      })
      .def_property_readonly("link_parents", [](const RobotModel& mdl) {
        std::vector<int64_t> v;
        for (const auto& l : mdl.links())
          v.push_back(l.parent_joint < 0 ? -1 : mdl.joints()[static_cast<size_t>(l.parent_joint)].parent);
        return to_numpy(v, {static_cast<py::ssize_t>(v.size())});
      })
      .def_property_readonly("joint_names", [](const RobotModel& mdl) {
        std::vector<std::string> names;
        for (int i = 0; i < mdl.n_dof(); ++i) names.push_back(mdl.joints()[static_cast<size_t>(i)].name);
        return names;
      })
      .def_property_readonly("joint_limits", [](const RobotModel& mdl) {
        // n_dof x 4: lower (rad), upper (rad), effort (N m), velocity (rad/s)
        std::vector<double> v;
        for (int i = 0; i < mdl.n_dof(); ++i) {
          const auto& j = mdl.joints()[static_cast<size_t>(i)];
          v.insert(v.end(), {j.lower, j.upper, j.effort, j.velocity});
        }
        return to_numpy(v, {static_cast<py::ssize_t>(mdl.n_dof()), py::ssize_t(4)});
      })
      .def_property_readonly("joint_child_links", [](const RobotModel& mdl) {
        std::vector<int64_t> v;
        for (int i = 0; i < mdl.n_dof(); ++i) v.push_back(mdl.joints()[static_cast<size_t>(i)].child);
        return to_numpy(v, {static_cast<py::ssize_t>(v.size())});
      })
      .def("boxes", [](const RobotModel& mdl) {
        // [(link index, collision name, size (3,), pose in link frame (7,))]
        py::list out;
        for (size_t l = 0; l < mdl.links().size(); ++l)
          for (const auto& b : mdl.links()[l].boxes) {
            std::vector<double> size{b.size.x(), b.size.y(), b.size.z()}, pose(7);
            pose_to(b.origin, pose.data());
            out.append(py::make_tuple(l, b.name, to_numpy(size, {3}), to_numpy(pose, {7})));
          }
        return out;
      })
      .def("forward_kinematics", [](const RobotModel& mdl, FloatArray root_pose, FloatArray q) {
        if (q.ndim() != 1 || q.shape(0) != mdl.n_dof())
          throw std::invalid_argument("q.shape should be (" + std::to_string(mdl.n_dof()) + ",)");
        const auto frames = mdl.forward_kinematics(pose_from(root_pose), std::vector<double>(q.data(), q.data() + q.shape(0)));
        py::array_t<double> out({static_cast<py::ssize_t>(frames.size()), py::ssize_t(7)});
        for (size_t i = 0; i < frames.size(); ++i) pose_to(frames[i], out.mutable_data(static_cast<py::ssize_t>(i)));
        return out;
      }, py::arg("root_pose"), py::arg("q"));

  // PhysicsParams' attributes and settings() come from its one table (world.hpp).
  py::class_<PhysicsParams> physics(m, "PhysicsParams");
  physics.def(py::init<>())
      .def_readwrite("mu", &PhysicsParams::mu, "Coulomb friction, from the robot model");
#define EVOHUM_BIND_SETTING(type, name, value, doc) bind_setting<type>(physics, #name, &PhysicsParams::name, doc);
  EVOHUM_PHYSICS_SETTINGS(EVOHUM_BIND_SETTING)
#undef EVOHUM_BIND_SETTING
  physics.def_static("settings", []() {
    // [(name, default, choices or None, doc)], in the table's order.
    const PhysicsParams defaults;
    py::list out;
#define EVOHUM_DESCRIBE_SETTING(type, name, value, doc) \
    out.append(py::make_tuple(#name, setting_value(defaults.name), setting_choices<type>(), doc));
    EVOHUM_PHYSICS_SETTINGS(EVOHUM_DESCRIBE_SETTING)
#undef EVOHUM_DESCRIBE_SETTING
    return out;
  }, "The core's physics settings: (name, default, choices or None, doc) in the table's order.");

  py::class_<PropSpec>(m, "PropSpec", "A free rigid body in the scene besides the robot (a ball to kick).")
      .def(py::init<>())
      .def_readwrite("name", &PropSpec::name)
      .def_property("shape", [](const PropSpec& p) { return prop_shape_name(p.shape); },
                    [](PropSpec& p, const std::string& name) { p.shape = prop_shape_from_name(name); },
                    "'sphere' or 'box'")
      .def_readwrite("radius", &PropSpec::radius, "m (a sphere)")
      .def_property("size", [](const PropSpec& p) { return std::vector<double>{p.size.x(), p.size.y(), p.size.z()}; },
                    [](PropSpec& p, const std::vector<double>& v) {
                      if (v.size() != 3) throw std::invalid_argument("prop size should hold 3 extents (m)");
                      p.size = Eigen::Vector3d(v[0], v[1], v[2]);
                    }, "m, full extents along x, y, z (a box)")
      .def_readwrite("mass", &PropSpec::mass, "kg, uniform density")
      .def_readwrite("friction", &PropSpec::friction, "Coulomb friction of its every contact")
      .def_readwrite("rolling_friction", &PropSpec::rolling_friction, "m: rolling resistance torque per unit normal force")
      .def_readwrite("restitution", &PropSpec::restitution, "0..1: the share of approach speed a bounce returns")
      .def_property("position", [](const PropSpec& p) { return std::vector<double>{p.position.x(), p.position.y(), p.position.z()}; },
                    [](PropSpec& p, const std::vector<double>& v) {
                      if (v.size() != 3) throw std::invalid_argument("prop position should hold x, y, z (m)");
                      p.position = Eigen::Vector3d(v[0], v[1], v[2]);
                    }, "m: its centre as an episode starts, at rest")
      .def("validate", &PropSpec::validate);

  py::class_<EpisodeSettings>(m, "EpisodeSettings")
      .def(py::init<>())
      .def("add_point", [](EpisodeSettings& s, const std::string& name, int link, std::vector<double> offset) {
        if (offset.size() != 3) throw std::invalid_argument("offset.size should be 3");
        s.points.push_back({name, link, Eigen::Vector3d(offset[0], offset[1], offset[2])});
      })
      .def_property("fall_geoms",
                    [](const EpisodeSettings& s) { return std::vector<bool>(s.fall_geoms.begin(), s.fall_geoms.end()); },
                    [](EpisodeSettings& s, const std::vector<bool>& v) { s.fall_geoms.assign(v.begin(), v.end()); })
      .def_readwrite("max_torso_tilt", &EpisodeSettings::max_torso_tilt)
      .def_readwrite("stop_at_fall", &EpisodeSettings::stop_at_fall)
      .def_readwrite("record_every", &EpisodeSettings::record_every)
      .def_readwrite("max_speed", &EpisodeSettings::max_speed)
      .def_readwrite("max_height", &EpisodeSettings::max_height)
      .def_readwrite("max_angular_speed", &EpisodeSettings::max_angular_speed)
      .def_readwrite("max_flight_steps", &EpisodeSettings::max_flight_steps)
      .def_readwrite("props", &EpisodeSettings::props, "the props (PropSpec) placed in every episode")
      .def_readwrite("fall_clearance", &EpisodeSettings::fall_clearance,
                     "m: a fall geom this close to the floor counts as touching it (0: contact only)");

  py::class_<Simulator>(m, "Simulator")
      .def(py::init<RobotModel, PhysicsParams, std::vector<double>, std::vector<double>, std::vector<double>, double,
                    unsigned long, double>(),
           py::arg("model"), py::arg("physics"), py::arg("kp"), py::arg("kd"), py::arg("standby"),
           py::arg("settle_time"), py::arg("seed"), py::arg("drop_height") = 0.001,
           py::call_guard<py::gil_scoped_release>())
      .def_property("prefix_cache_capacity", &Simulator::prefix_cache_capacity, &Simulator::set_prefix_cache_capacity,
                    "States the prefix cache holds (about 5 kB each; 0 = off). It changes no result.")
      .def("prefix_cache_stats", [](const Simulator& sim) {
        const PrefixCacheStats st = sim.prefix_cache_stats();
        py::dict d;
        d["episodes"] = st.episodes;
        d["resumed"] = st.resumed;
        d["steps_skipped"] = st.steps_skipped;
        d["stored"] = st.stored;
        d["entries"] = st.entries;
        return d;
      })
      .def("clear_prefix_cache", &Simulator::clear_prefix_cache)
      .def_property_readonly_static("default_prefix_cache_entries",
                                    [](py::object) { return Simulator::kDefaultPrefixCacheEntries; })
      .def_property_readonly("geom_names", &Simulator::geom_names)
      .def_property_readonly("n_geoms", &Simulator::n_geoms)
      .def("initial_link_poses", [](const Simulator& sim) {
        const auto& st = sim.initial_state();
        const auto& links = sim.model().links();
        py::array_t<double> out({static_cast<py::ssize_t>(st.size()), py::ssize_t(7)});
        for (size_t i = 0; i < st.size(); ++i) {
          Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
          t.linear() = Eigen::Quaterniond(st[i][3], st[i][4], st[i][5], st[i][6]).normalized().toRotationMatrix();
          t.translation() = Eigen::Vector3d(st[i][0], st[i][1], st[i][2]) - t.linear() * links[i].com;
          pose_to(t, out.mutable_data(static_cast<py::ssize_t>(i)));
        }
        return out;
      })
      .def("run_references", [](const Simulator& sim, FloatArray refs, const EpisodeSettings& settings) {
        const int D = sim.model().n_dof();
        if (refs.ndim() != 3 || refs.shape(2) != D)
          throw std::invalid_argument("refs.shape should be (episodes, steps, " + std::to_string(D) + ")");
        sim.validate_settings(settings);
        std::vector<EpisodeResult> results(static_cast<size_t>(refs.shape(0)));
        {
          py::gil_scoped_release release;
          std::lock_guard<std::mutex> lock(ode_mutex());
          for (py::ssize_t e = 0; e < refs.shape(0); ++e)
            results[static_cast<size_t>(e)] = sim.run_reference(refs.data(e), refs.shape(1), settings);
        }
        return pack_results(results, sim, settings.points.size(), settings.props.size());
      }, py::arg("refs"), py::arg("settings"));
}
