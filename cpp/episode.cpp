#include "episode.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>

#include "ode_errors.hpp"
#include "outcome.hpp"

namespace evohum {

Simulator::Simulator(RobotModel model, PhysicsParams physics, std::vector<double> kp,
                     std::vector<double> kd, std::vector<double> standby, double settle_time,
                     unsigned long seed, double drop_height)
    : model_(std::move(model)), physics_(physics), kp_(std::move(kp)), kd_(std::move(kd)),
      standby_(std::move(standby)), seed_(seed) {
  ensure_ode_initialised();
  const size_t n_dof = static_cast<size_t>(model_.n_dof());
  auto check = [&](const std::vector<double>& v, const char* name, bool positive) {
    if (v.size() != n_dof)
      throw std::invalid_argument(std::string(name) + ".size should be " + std::to_string(n_dof) +
                                  ", got " + std::to_string(v.size()));
    for (double x : v)
      if (!std::isfinite(x) || (positive && x < 0))
        throw std::invalid_argument(std::string(name) + " must be finite" + (positive ? " and >= 0" : ""));
  };
  check(kp_, "kp", true);
  check(kd_, "kd", true);
  check(standby_, "standby", false);
  if (!(physics_.dt > 0 && std::isfinite(physics_.dt)))
    throw std::invalid_argument("physics dt must be finite and > 0, got " + std::to_string(physics_.dt));
  if (physics_.iterations < 1)
    throw std::invalid_argument("physics iterations must be >= 1, got " + std::to_string(physics_.iterations));
  if (!(physics_.high_gain_max_torque > 0))
    throw std::invalid_argument("physics high_gain_max_torque must be > 0");
  if (!(settle_time >= 0)) throw std::invalid_argument("settle_time must be >= 0");
  if (!(drop_height >= 0 && std::isfinite(drop_height))) throw std::invalid_argument("drop_height must be finite and >= 0");
  for (size_t i = 0; i < n_dof; ++i) {
    const auto& j = model_.joints()[i];
    if (standby_[i] < j.lower || standby_[i] > j.upper)
      throw std::invalid_argument("standby angle of '" + j.name + "' (" + std::to_string(standby_[i]) +
                                  " rad) is outside its range");
  }

  // Standby pose with the lowest box corner drop_height (default 1 mm) above the floor.
  const auto frames = model_.forward_kinematics(Eigen::Isometry3d::Identity(), standby_);
  double lowest = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < frames.size(); ++i)
    for (const auto& box : model_.links()[i].boxes)
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner(((c & 1) ? 0.5 : -0.5) * box.size.x(), ((c & 2) ? 0.5 : -0.5) * box.size.y(),
                                     ((c & 4) ? 0.5 : -0.5) * box.size.z());
        lowest = std::min(lowest, (frames[i] * box.origin * corner).z());
        ++n_geoms_;
      }
  n_geoms_ /= 8;
  Eigen::Isometry3d root = Eigen::Isometry3d::Identity();
  if (std::isfinite(lowest)) root.translation().z() = drop_height - lowest;

  // High-gain settling holds every joint: one rigid body when welding is on.
  const bool weld = physics_.welds_held_joints();
  World world(model_, physics_, kp_, kd_, weld ? std::vector<char>(n_dof, 1) : std::vector<char>{},
              weld ? standby_ : std::vector<double>{});
  world.set_kinematic_pose(root, standby_);
  dRandSetSeed(seed_);
  const int64_t settle_steps = static_cast<int64_t>(std::llround(settle_time / physics_.dt));
  for (int64_t i = 0; i < settle_steps; ++i) world.step(standby_.data());
  if (!world.state_is_sane(50.0, 500.0))
    throw std::runtime_error("the robot became unstable while settling in its standby pose");
  initial_state_ = world.body_states();
  for (int j = 0; j < model_.n_dof(); ++j) initial_q_.push_back(world.joint_angle(j));
}

std::vector<std::string> Simulator::geom_names() const {
  std::vector<std::string> names;
  for (const auto& link : model_.links())
    for (const auto& box : link.boxes) names.push_back(link.name + "/" + box.name);
  return names;
}

void validate_groups(const RobotModel& model, const std::vector<JointGroup>& groups) {
  for (size_t g = 0; g < groups.size(); ++g) {
    const auto& group = groups[g];
    if (group.joints.empty()) throw std::invalid_argument("joint group " + std::to_string(g) + " is empty");
    if (!(group.speed >= 0) || !std::isfinite(group.speed))
      throw std::invalid_argument("joint group " + std::to_string(g) + ": speed should be finite and >= 0 (0: the episode's)");
    if (group.signs.size() != group.joints.size() || group.offsets.size() != group.joints.size())
      throw std::invalid_argument("joint group " + std::to_string(g) + ": signs and offsets need one value per joint");
    for (int j : group.joints)
      if (j < 0 || j >= model.n_dof())
        throw std::invalid_argument("joint group " + std::to_string(g) + ": joint index " + std::to_string(j) +
                                    " is outside [0, " + std::to_string(model.n_dof()) + ")");
  }
}

void Simulator::validate_settings(const EpisodeSettings& s) const {
  for (const auto& p : s.points)
    if (p.link < 0 || p.link >= static_cast<int>(model_.links().size()) || !p.offset.allFinite())
      throw std::invalid_argument("reference point '" + p.name + "' has a bad link index or offset");
  if (!s.fall_geoms.empty() && static_cast<int>(s.fall_geoms.size()) != n_geoms_)
    throw std::invalid_argument("fall_geoms.size should be " + std::to_string(n_geoms_) + ", got " +
                                std::to_string(s.fall_geoms.size()));
  if (s.record_every < 0) throw std::invalid_argument("record_every must be >= 0");
  if (!(s.max_height > 0)) throw std::invalid_argument("max_height must be > 0");
  if (!(s.fall_clearance >= 0 && std::isfinite(s.fall_clearance)))
    throw std::invalid_argument("fall_clearance must be finite and >= 0 (m)");
  for (size_t p = 0; p < s.props.size(); ++p) {
    s.props[p].validate();
    for (size_t q = 0; q < p; ++q)
      if (s.props[q].name == s.props[p].name)
        throw std::invalid_argument("two props are named '" + s.props[p].name + "'");
  }
}

int64_t genome_to_reference(const RobotModel& model, const std::vector<double>& standby, const int64_t* genome,
                            int64_t length, const std::vector<JointGroup>& groups, int64_t n_slots,
                            int64_t steps_per_slot, double dt, double speed, std::vector<double>& refs,
                            int64_t hold_steps) {
  if (hold_steps < 0) throw std::invalid_argument("hold_steps must be >= 0");
  const int64_t n_steps = n_slots * steps_per_slot;
  const size_t n_dof = static_cast<size_t>(model.n_dof());
  if (standby.size() != n_dof)
    throw std::invalid_argument("standby.size should be " + std::to_string(n_dof) + ", got " +
                                std::to_string(standby.size()));
  refs.resize(static_cast<size_t>(n_steps + hold_steps) * n_dof);
  for (int64_t i = 0; i < n_steps; ++i)
    std::copy(standby.begin(), standby.end(), refs.begin() + static_cast<std::ptrdiff_t>(i * n_dof));
  std::vector<int64_t> times(static_cast<size_t>(length)), types(static_cast<size_t>(length));
  std::vector<double> q(static_cast<size_t>(n_steps));
  for (size_t g = 0; g < groups.size(); ++g) {
    const int64_t* chromosome = genome + static_cast<int64_t>(g) * length * 2;
    for (int64_t k = 0; k < length; ++k) {
      times[static_cast<size_t>(k)] = chromosome[2 * k];
      types[static_cast<size_t>(k)] = chromosome[2 * k + 1];
    }
    const auto& group = groups[g];
    const auto& primary = model.joints()[static_cast<size_t>(group.joints[0])];
    DecodeParams params{n_slots, steps_per_slot, dt, group.speed > 0 ? group.speed : speed,
                        standby[static_cast<size_t>(group.joints[0])], primary.lower, primary.upper};
    try {
      validate_chromosome(times.data(), types.data(), length, length, params);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("chromosome of joint group " + std::to_string(g) + " (" + primary.name +
                                  "): " + e.what());
    }
    decode_into(slot_directions(times.data(), types.data(), length, n_slots), params, q.data());
    for (size_t k = 0; k < group.joints.size(); ++k) {
      const size_t j = static_cast<size_t>(group.joints[k]);
      const auto& joint = model.joints()[j];
      for (int64_t i = 0; i < n_steps; ++i)
        refs[static_cast<size_t>(i) * n_dof + j] =
            std::min(std::max(group.signs[k] * q[static_cast<size_t>(i)] + group.offsets[k], joint.lower), joint.upper);
    }
  }
  for (int64_t i = n_steps; i < n_steps + hold_steps; ++i)
    std::copy(refs.begin() + static_cast<std::ptrdiff_t>((n_steps - 1) * static_cast<int64_t>(n_dof)),
              refs.begin() + static_cast<std::ptrdiff_t>(n_steps * static_cast<int64_t>(n_dof)),
              refs.begin() + static_cast<std::ptrdiff_t>(i * static_cast<int64_t>(n_dof)));
  return n_steps + hold_steps;
}

namespace {

// splitmix64's finaliser: a well-mixed 64-bit function of a 64-bit word.
uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

uint64_t bits_of(double x) {
  uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// Two independent 64-bit hashes over a growing prefix of the reference rows, on their
// exact bits. Rows are only ever added, in order, as the episode needs longer prefixes.
class PrefixHasher {
 public:
  PrefixHasher(const double* refs, int n_dof, uint64_t seed1, uint64_t seed2)
      : refs_(refs), n_dof_(n_dof), h1_(seed1), h2_(seed2) {}
  // The key of a state at `step` whose past depends on the first `rows` rows.
  PrefixCache::Key key(int64_t step, int64_t rows) {
    for (; rows_ < rows; ++rows_)
      for (int j = 0; j < n_dof_; ++j) {
        const uint64_t b = bits_of(refs_[rows_ * n_dof_ + j]);
        h1_ = mix64(h1_ ^ b);
        h2_ = mix64(h2_ + (b ^ 0x2545f4914f6cdd1dULL)) * 0xff51afd7ed558ccdULL;
      }
    return {step, h1_, h2_};
  }

 private:
  const double* refs_;
  int n_dof_;
  int64_t rows_ = 0;
  uint64_t h1_, h2_;
};

// Everything besides the references that an episode's course depends on (the Simulator's
// own model, physics and start state are fixed for its cache).
uint64_t settings_hash(const EpisodeSettings& s, int64_t n_steps, uint64_t h) {
  auto add = [&h](uint64_t x) { h = mix64(h ^ x); };
  add(static_cast<uint64_t>(n_steps));
  add(s.points.size());
  for (const auto& p : s.points) {
    add(static_cast<uint64_t>(p.link));
    for (int k = 0; k < 3; ++k) add(bits_of(p.offset[k]));
  }
  add(s.fall_geoms.size());
  for (char f : s.fall_geoms) add(static_cast<uint64_t>(f));
  add(bits_of(s.max_torso_tilt));
  add(s.stop_at_fall ? 1 : 0);
  add(bits_of(s.max_speed));
  add(bits_of(s.max_height));
  add(bits_of(s.max_angular_speed));
  add(static_cast<uint64_t>(s.max_flight_steps));
  add(bits_of(s.fall_clearance));
  add(s.props.size());
  for (const auto& p : s.props) {
    add(static_cast<uint64_t>(p.shape));
    for (double x : {p.radius, p.size.x(), p.size.y(), p.size.z(), p.mass, p.friction, p.rolling_friction,
                     p.restitution, p.position.x(), p.position.y(), p.position.z()})
      add(bits_of(x));
  }
  return h;
}

void write_pose(const Eigen::Isometry3d& t, double* out) {
  const Eigen::Quaterniond q(t.linear());
  out[0] = t.translation().x();
  out[1] = t.translation().y();
  out[2] = t.translation().z();
  out[3] = q.w();
  out[4] = q.x();
  out[5] = q.y();
  out[6] = q.z();
}

}  // namespace

// evohum-size: one episode's step loop, whose steps share its state (welds, calm counts, the
// prefix cache's hasher, the last sane state) through the lambdas below. What a fall, a
// flight and the tilt are is outcome.hpp's, shared with the MuJoCo engine.
EpisodeResult Simulator::run_reference(const double* refs, int64_t n_steps,
                                       const EpisodeSettings& s) const {
  ensure_ode_initialised();
  const auto wall_start = std::chrono::steady_clock::now();
  const int n_dof = model_.n_dof();
  const size_t n_points = s.points.size();
  const size_t n_links = model_.links().size();
  EpisodeResult r;
  r.min_point_z.assign(n_points, std::numeric_limits<double>::infinity());
  r.max_point_z.assign(n_points, -std::numeric_limits<double>::infinity());
  r.final_points.assign(n_points * 3, 0.0);
  r.final_links.assign(n_links * 7, 0.0);
  r.final_q.assign(static_cast<size_t>(n_dof), 0.0);
  r.peak_torque.assign(static_cast<size_t>(n_dof), 0.0);
  r.over_effort_steps.assign(static_cast<size_t>(n_dof), 0);
  const size_t n_props = s.props.size();
  r.final_props.assign(n_props * 7, 0.0);
  r.prop_peak_speed.assign(n_props, 0.0);
  r.prop_first_contact_step.assign(n_props, -1);
  r.prop_first_contact_link.assign(n_props, -1);
  const bool high_gain = physics_.servo == Servo::HighGain;
  // A capped motor at its cap reads back its effort to within rounding: only more than
  // that is over it (a range stop's force, which has no limit). Otherwise exactly 1.
  const double over_effort_factor = high_gain && physics_.high_gain_effort_limit ? 1 + 1e-9 : 1.0;
  const std::vector<double> effort = scaled_efforts(model_, physics_);

  // High-gain: a joint is welded (its links one rigid body) while its reference holds
  // still. welded_at(i) says which joints are welded during step i: those still from
  // `margin` steps before it to `margin` steps after it, so a joint that pauses only
  // briefly stays a hinge and the world is rebuilt only when the set really changes.
  // Capped motors (high_gain_effort_limit) with effort_weld "within_effort": the same
  // reference-driven welds, less the joints released because their weld carried more
  // than their effort (see the step loop).
  const bool effort_welding = physics_.welds_within_effort();
  const bool welding = physics_.welds_held_joints() || effort_welding;
  std::vector<int64_t> moving_prefix;  // (n_steps + 1) x n_dof prefix sums of "moves in step i"
  const int64_t margin = std::max<int64_t>(1, std::llround(0.01 / physics_.dt));
  auto start_angle = [&](int64_t i, int j) {  // the joint's angle as step i begins
    return i == 0 ? standby_[static_cast<size_t>(j)] : refs[(i) * n_dof + j];
  };
  if (welding) {
    moving_prefix.assign(static_cast<size_t>((n_steps + 1) * n_dof), 0);
    for (int64_t i = 0; i < n_steps; ++i)
      for (int j = 0; j < n_dof; ++j) {
        const double target = refs[std::min(i + 1, n_steps - 1) * n_dof + j];
        moving_prefix[static_cast<size_t>((i + 1) * n_dof + j)] =
            moving_prefix[static_cast<size_t>(i * n_dof + j)] + (target != start_angle(i, j) ? 1 : 0);
      }
  }
  auto welded_at = [&](int64_t i, std::vector<char>& mask) {  // into mask (n_dof)
    mask.resize(static_cast<size_t>(n_dof));
    const int64_t a = std::max<int64_t>(0, i - margin), b = std::min(n_steps, i + margin + 1);
    for (int j = 0; j < n_dof; ++j)
      mask[static_cast<size_t>(j)] = moving_prefix[static_cast<size_t>(b * n_dof + j)] ==
                                     moving_prefix[static_cast<size_t>(a * n_dof + j)];
  };
  std::vector<char> welded, next_welded;
  if (welding) welded_at(0, welded);
  // Effort welding starts with the held joints welded that the settled state has at
  // their standby angles (a joint that sagged while settling stays a capped motor).
  if (effort_welding)
    for (size_t k = 0; k < welded.size(); ++k)
      if (std::fabs(initial_q_[k] - standby_[k]) > physics_.effort_weld_rejoin_tolerance) welded[k] = 0;
  auto weld_angles = [&](int64_t i) {
    std::vector<double> q(static_cast<size_t>(n_dof));
    for (int j = 0; j < n_dof; ++j) q[static_cast<size_t>(j)] = start_angle(i, j);
    return q;
  };
  const bool recording = s.record_every > 0;

  // The prefix cache: states stored at weld rebuilds, keyed by the reference rows that
  // decided them (rows up to the look-ahead of the rebuild step's welds, and the step's
  // own reference). An episode starts at the latest rebuild whose state is stored; the
  // steps before it would repeat an earlier episode's bit for bit. With effort welding a
  // rebuild's step depends on the state (a weld released), but the state is still a
  // function of those rows: the entry keeps the welds and calm counts too, and an episode
  // looks for a stored rebuild at every step.
  const bool caching = welding && !recording && prefix_cache_->capacity() > 0;
  PrefixHasher hasher(refs, n_dof, settings_hash(s, n_steps, 0x243f6a8885a308d3ULL),
                      settings_hash(s, n_steps, 0x13198a2e03707344ULL));
  auto key_at = [&](int64_t i) { return hasher.key(i, std::min(i + margin + 1, n_steps - 1) + 1); };
  int64_t first_step = 0;
  std::shared_ptr<const PrefixCache::Entry> stored;
  if (caching && effort_welding) {
    // A hasher of its own: the rebuilds below key their entries as the steps go by.
    PrefixHasher scan = hasher;
    for (int64_t i = 1; i < n_steps; ++i) {
      auto entry = prefix_cache_->find(scan.key(i, std::min(i + margin + 1, n_steps - 1) + 1));
      if (!entry) continue;
      stored = std::move(entry);
      first_step = i;
    }
    prefix_cache_->count(stored != nullptr, first_step);
  } else if (caching) {
    std::vector<char> mask = welded, probe;
    for (int64_t i = 1; i < n_steps; ++i) {
      welded_at(i, probe);
      if (probe == mask) continue;
      mask.swap(probe);
      auto entry = prefix_cache_->find(key_at(i));
      if (!entry) break;
      stored = std::move(entry);
      first_step = i;
    }
    prefix_cache_->count(stored != nullptr, first_step);
  }

  // Effort welding: per hinge, the steps in a row it has ended at its reference with its
  // motor within effort_weld_rejoin_ratio x its effort ("calm"). A held joint is welded
  // at the start and stays welded while its weld's torque is within its effort; a hinge
  // (moving before, or released by a weld that carried too much) becomes a weld once its
  // reference holds still and it has been calm for effort_weld_rejoin_steps steps, so a
  // lagging joint is never snapped to its reference and a released weld does not re-form
  // the next step (hysteresis).
  std::vector<int64_t> calm(static_cast<size_t>(n_dof), 0);
  std::unique_ptr<World> w;
  if (stored) {  // exactly as the rebuild at first_step made it
    if (effort_welding) {
      welded = stored->welded;
      calm = stored->calm;
    } else {
      welded_at(first_step, welded);
    }
    w = std::make_unique<World>(model_, physics_, kp_, kd_, welded, weld_angles(first_step), s.props);
    w->set_body_states(stored->links);
    r = stored->result;
    dRandSetSeed(stored->ode_seed);
  } else {
    w = std::make_unique<World>(model_, physics_, kp_, kd_, welded,
                                welded.empty() ? std::vector<double>{} : weld_angles(0), s.props);
    w->set_body_states(initial_state_);  // the props at rest where the world placed them
    dRandSetSeed(seed_);  // QuickStep's row shuffling draws from this process-wide seed
  }

  // Per step: reference-point altitudes and torso tilt. The full state (links, joints)
  // is read only for recorded frames and at the end, to keep the step loop lean.
  auto observe_points = [&]() {
    for (size_t p = 0; p < n_points; ++p) {
      const Eigen::Vector3d x = w->link_pose(s.points[p].link) * s.points[p].offset;
      for (int k = 0; k < 3; ++k) r.final_points[3 * p + static_cast<size_t>(k)] = x[k];
      r.min_point_z[p] = std::min(r.min_point_z[p], x.z());
      r.max_point_z[p] = std::max(r.max_point_z[p], x.z());
    }
    const double tilt = outcome::torso_tilt(w->link_pose(0).linear()(2, 2));
    r.max_torso_tilt = std::max(r.max_torso_tilt, tilt);
    return tilt;
  };
  auto observe_full = [&]() {
    for (size_t l = 0; l < n_links; ++l) write_pose(w->link_pose(static_cast<int>(l)), &r.final_links[7 * l]);
    for (int j = 0; j < n_dof; ++j) r.final_q[static_cast<size_t>(j)] = w->joint_angle(j);
    for (size_t p = 0; p < n_props; ++p) {
      const BodyState st = w->prop_state(static_cast<int>(p));
      std::copy(st.begin(), st.begin() + 7, r.final_props.begin() + static_cast<std::ptrdiff_t>(7 * p));
    }
  };
  auto record_frame = [&](double time) {
    observe_full();
    auto& rec = r.recording;
    rec.time.push_back(time);
    rec.q.insert(rec.q.end(), r.final_q.begin(), r.final_q.end());
    rec.points.insert(rec.points.end(), r.final_points.begin(), r.final_points.end());
    rec.links.insert(rec.links.end(), r.final_links.begin(), r.final_links.end());
    for (int j = 0; j < n_dof; ++j) rec.torque.push_back(time > 0 ? w->joint_torque(j) : 0.0);
    rec.props.insert(rec.props.end(), r.final_props.begin(), r.final_props.end());
    ++rec.frames;
  };

  if (!stored) {
    observe_points();
    if (recording) record_frame(0.0);
  }
  std::vector<BodyState> last_sane;
  w->snapshot(last_sane);
  std::vector<BodyState> rebuild_links;
  // A new world with `welded`, in the current state, at the start of step i, before ODE's
  // seed is `seed` (what the step draws from): stored for the episodes that share the
  // references up to the key's rows.
  auto rebuild = [&](int64_t i, unsigned long seed) {
    w->body_states(rebuild_links);
    w = std::make_unique<World>(model_, physics_, kp_, kd_, welded, weld_angles(i), s.props);
    w->set_body_states(rebuild_links);
    w->snapshot(last_sane);
    ++r.rebuilds;
    if (caching) {
      auto entry = std::make_shared<PrefixCache::Entry>();
      entry->links = rebuild_links;
      entry->result = r;
      entry->ode_seed = seed;
      entry->welded = welded;
      entry->calm = calm;
      prefix_cache_->store(key_at(i), std::move(entry));
    }
  };
  for (int64_t i = first_step; i < n_steps; ++i) {
    // Pd aims at the reference of the step's start; high-gain reaches the next one.
    const double* q_ref = refs + (high_gain ? std::min(i + 1, n_steps - 1) : i) * n_dof;
    for (int j = 0; j < n_dof; ++j)
      if (!std::isfinite(q_ref[j]))
        throw std::invalid_argument("reference angle of joint " + model_.joints()[static_cast<size_t>(j)].name +
                                    " at step " + std::to_string(i) + " is not finite");
    if (welding && i > first_step) {
      welded_at(i, next_welded);
      if (effort_welding)
        for (size_t k = 0; k < static_cast<size_t>(n_dof); ++k)
          if (next_welded[k] && !welded[k] && calm[k] < physics_.effort_weld_rejoin_steps) next_welded[k] = 0;
      if (next_welded != welded) {  // rebuild the world with the new welds, in the same state
        welded.swap(next_welded);
        rebuild(i, dRandGetSeed());
      }
    }
    const unsigned long seed_before = effort_welding ? dRandGetSeed() : 0;
    for (;;) {
      try {
        w->step(q_ref);
      } catch (const OdeError& e) {
        r.unstable = true;
        r.unstable_reason = e.what();
      }
      if (!effort_welding || r.unstable) break;
      // A weld that carried more than its joint's effort: undo the step and take it again
      // with that joint a capped motor (and so on, until every weld is within effort).
      bool over = false;
      for (int j = 0; j < n_dof; ++j) {
        const size_t k = static_cast<size_t>(j);
        if (welded[k] && w->is_welded(j) && std::fabs(w->joint_torque(j)) > effort[k]) {
          calm[k] = 0;
          welded[k] = 0;
          over = true;
          ++r.weld_releases;
        }
      }
      if (!over) break;
      w->restore(last_sane);
      dRandSetSeed(seed_before);
      rebuild(i, seed_before);
    }
    if (effort_welding && !r.unstable)
      for (int j = 0; j < n_dof; ++j) {
        const size_t k = static_cast<size_t>(j);
        if (w->is_welded(j)) continue;
        const bool at_reference = std::fabs(w->joint_angle(j) - q_ref[j]) <= physics_.effort_weld_rejoin_tolerance;
        const bool within = std::fabs(w->joint_torque(j)) <= physics_.effort_weld_rejoin_ratio * effort[k];
        calm[k] = at_reference && within ? calm[k] + 1 : 0;
      }
    if (!r.unstable && !w->state_is_sane(s.max_speed, s.max_angular_speed)) {
      r.unstable = true;
      r.unstable_reason = "state became non-finite or exceeded the speed bounds at step " + std::to_string(i);
    }
    if (!r.unstable && std::isfinite(s.max_height)) {
      const double top = w->highest_body();
      if (top > s.max_height) {
        r.unstable = true;
        r.unstable_reason = "the robot was thrown " + std::to_string(top) + " m into the air at step " + std::to_string(i) +
                            " (a physics failure: rigid joints driven against the floor)";
      }
    }
    const auto& contact = w->ground_contact();
    const bool airborne = std::none_of(contact.begin(), contact.end(), [](char c) { return c != 0; });
    if (!r.unstable && outcome::breaks_flight_limit(outcome::flight_run_after(r.flight_steps, airborne),
                                                    s.max_flight_steps)) {
      r.unstable = true;
      r.unstable_reason = "the robot flew " + std::to_string(r.flight_steps + 1) + " steps with nothing on the floor at step " +
                          std::to_string(i) + " (a jump that only the servos' unbounded torques allow)";
    }
    if (r.unstable) {
      w->restore(last_sane);  // report the last sane state: never a NaN
      observe_points();
      break;
    }
    r.steps = i + 1;
    for (int j = 0; j < n_dof; ++j) {
      const size_t k = static_cast<size_t>(j);
      r.peak_torque[k] = std::max(r.peak_torque[k], std::fabs(w->joint_torque(j)));
      if (std::fabs(w->joint_torque_demand(j)) > effort[k] * over_effort_factor) ++r.over_effort_steps[k];
    }
    for (size_t p = 0; p < n_props; ++p) {
      const BodyState st = w->prop_state(static_cast<int>(p));
      r.prop_peak_speed[p] = std::max(r.prop_peak_speed[p], std::sqrt(st[7] * st[7] + st[8] * st[8] + st[9] * st[9]));
      const int link = w->prop_robot_contact()[p];
      if (link >= 0 && r.prop_first_contact_step[p] < 0) {
        r.prop_first_contact_step[p] = r.steps;
        r.prop_first_contact_link[p] = link;
      }
    }
    r.flight_steps = outcome::flight_run_after(r.flight_steps, airborne);
    r.longest_flight_steps = std::max(r.longest_flight_steps, r.flight_steps);
    const double tilt = observe_points();
    if (recording && r.steps % s.record_every == 0) record_frame(static_cast<double>(r.steps) * physics_.dt);
    w->snapshot(last_sane);
    if (!r.fell) {
      const bool fell = outcome::is_fall(
          tilt, s.max_torso_tilt, s.fall_geoms, s.fall_clearance, [&](size_t g) { return contact[g] != 0; },
          [&](size_t g) { return w->geom_lowest_z(static_cast<int>(g)); });
      if (fell) {
        r.fell = true;
        r.fall_step = r.steps;
      }
    }
    if (r.fell && s.stop_at_fall) break;
  }
  // The last frame always holds the final state (an episode may stop between frames).
  if (recording && r.recording.time.back() != static_cast<double>(r.steps) * physics_.dt)
    record_frame(static_cast<double>(r.steps) * physics_.dt);
  observe_full();
  r.final_ground_contact.assign(w->ground_contact().begin(), w->ground_contact().end());
  r.elapsed = static_cast<double>(r.steps) * physics_.dt;
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return r;
}

}  // namespace evohum
