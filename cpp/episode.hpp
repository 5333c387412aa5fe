// Episodes: a robot settled in its standby pose, driven by a reference trajectory for a
// fixed number of steps, summarised by the metrics the tasks score. Every episode starts
// from the same settled state in a fresh world with ODE's random seed reset, so its
// result depends on nothing that ran before it in the process.
#pragma once
#include <cstdint>
#include <limits>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "decoder.hpp"
#include "world.hpp"

namespace evohum {

struct ReferencePoint {
  std::string name;
  int link = 0;                                     // link index
  Eigen::Vector3d offset = Eigen::Vector3d::Zero(); // in the link frame, m
};

// One joint group: one chromosome drives joints[0]; joint k receives
// signs[k] * q + offsets[k], clamped to its own range.
struct JointGroup {
  std::vector<int> joints;
  std::vector<double> signs;
  std::vector<double> offsets;
  double speed = 0.0;  // rad/s: this group's primitive speed; 0: the episode's
};

struct EpisodeSettings {
  std::vector<ReferencePoint> points;
  std::vector<char> fall_geoms;   // per geom: touching the floor means a fall (empty: none)
  double max_torso_tilt = std::numeric_limits<double>::infinity();  // rad; beyond = fall
  bool stop_at_fall = false;
  int record_every = 0;           // steps between recorded frames; 0 = no recording
  double max_speed = 50.0;        // m/s; beyond = unstable
  // m: a body's centre of mass above this is a robot thrown into the air, which only a
  // physics failure does (rigid joints driven against the floor); beyond = unstable
  double max_height = std::numeric_limits<double>::infinity();
  double max_angular_speed = 500.0;  // rad/s; beyond = unstable
  // steps: a flight (no geom on the floor) longer than this is a jump that only the
  // servos' unbounded torques allow, and ends the episode as unstable (-1: flights are
  // only reported)
  int64_t max_flight_steps = -1;
  // m: a fall geom whose lowest point comes this close to the floor counts as touching
  // it (0: only an actual contact does). A margin: a trunk that skims the floor in ODE
  // touches it under a softer contact, in MuJoCo or on the real robot.
  double fall_clearance = 0.0;
  // Free bodies in the scene besides the robot (a ball to kick), each at rest at its
  // position as the episode starts; reported in EpisodeResult's prop fields.
  std::vector<PropSpec> props;
};

struct Recording {
  int frames = 0;
  std::vector<double> time;    // frames, s
  std::vector<double> q;       // frames x n_dof, rad
  std::vector<double> points;  // frames x n_points x 3, m
  std::vector<double> links;   // frames x n_links x 7 (xyz, wxyz)
  std::vector<double> torque;  // frames x n_dof, N m applied in the step before the frame
  std::vector<double> props;   // frames x n_props x 7 (centre xyz, wxyz)
};

struct EpisodeResult {
  int64_t steps = 0;          // physics steps simulated
  double elapsed = 0.0;       // s simulated
  double wall_seconds = 0.0;  // wall-clock time the episode took (benchmarks)
  bool fell = false;
  int64_t fall_step = -1;     // first step at which the fall criterion held, -1 if never
  bool unstable = false;      // the state blew up (or ODE failed); the results are the last sane state
  std::string unstable_reason;
  double max_torso_tilt = 0.0;             // rad, over the episode
  std::vector<double> final_points;        // n_points x 3
  std::vector<double> min_point_z;         // n_points
  std::vector<double> max_point_z;         // n_points
  std::vector<double> final_links;         // n_links x 7
  std::vector<double> final_q;             // n_dof
  std::vector<char> final_ground_contact;  // n_geoms
  std::vector<double> peak_torque;         // n_dof, max |torque| over the steps, N m
  std::vector<int64_t> over_effort_steps;  // n_dof, steps whose torque demand exceeded the joint's effort
  // Flight: steps after which no geom touched the floor. The high-gain servos' torques are
  // unbounded, so rigid joints driven against the floor can throw the robot into the
  // air, a jump the real robot's servos cannot make; tasks read the longest flight.
  int64_t longest_flight_steps = 0;  // the longest run of such steps
  int64_t flight_steps = 0;          // the run in progress at the last step (the prefix cache resumes it)
  // Welding (C++ only, for tests and measurements): worlds rebuilt after the first, and
  // with effort_weld "within_effort", welds released because they carried more than
  // their joint's effort (each one a step taken again).
  // Props (EpisodeSettings::props), each: its centre's final pose, its fastest centre
  // speed over the steps, and the step and robot link of its first contact with the
  // robot (-1: never touched).
  std::vector<double> final_props;                // n_props x 7 (xyz, wxyz)
  std::vector<double> prop_peak_speed;            // n_props, m/s
  std::vector<int64_t> prop_first_contact_step;   // n_props
  std::vector<int> prop_first_contact_link;       // n_props
  int64_t rebuilds = 0;
  int64_t weld_releases = 0;
  Recording recording;
};

// The reference angles a genome drives the servos with (docs/decoding.md): genome is
// n_groups x length x 2 (time, type) int64, one chromosome per group; standby (n_dof
// angles, rad) is where every joint starts and what joints outside every group hold.
// Fills refs (n_slots*steps_per_slot + hold_steps x n_dof, row-major: the decoded motion,
// then its last row held) and returns the number of steps. It needs no world: every
// engine drives its servos with the same references.
int64_t genome_to_reference(const RobotModel& model, const std::vector<double>& standby, const int64_t* genome,
                            int64_t length, const std::vector<JointGroup>& groups, int64_t n_slots,
                            int64_t steps_per_slot, double dt, double speed, std::vector<double>& refs,
                            int64_t hold_steps = 0);
void validate_groups(const RobotModel& model, const std::vector<JointGroup>& groups);

// How much work the prefix cache (Simulator::set_prefix_cache_capacity) saved.
struct PrefixCacheStats {
  int64_t episodes = 0;       // episodes that could use it (high-gain, welding, not recording)
  int64_t resumed = 0;        // of those, episodes started from a stored state
  int64_t steps_skipped = 0;  // physics steps those episodes did not simulate again
  int64_t stored = 0;         // states stored
  int64_t entries = 0;        // states held now
};

// Stored episode states, keyed by the references that led to them. Welded high-gain
// episodes rebuild their world whenever the set of held joints changes, from the link
// states alone; a state stored at such a rebuild is where every episode whose
// references agree up to that step (and its weld look-ahead) would be, bit for bit.
// The hill climber's neighbours and the GA's children share long prefixes with genomes
// simulated before them, so they start there. Least recently used states are dropped.
class PrefixCache {
 public:
  struct Key {
    int64_t step = 0;
    uint64_t h1 = 0, h2 = 0;  // 128-bit hash of the settings, the episode length and the reference rows
    bool operator==(const Key& o) const { return step == o.step && h1 == o.h1 && h2 == o.h2; }
  };
  struct KeyHash {
    size_t operator()(const Key& k) const { return static_cast<size_t>(k.h1 ^ (k.h2 * 0x9e3779b97f4a7c15ULL) ^ static_cast<uint64_t>(k.step)); }
  };
  struct Entry {
    std::vector<BodyState> links;  // link states the world is rebuilt from
    EpisodeResult result;          // the episode's summary so far (steps done: the key's step)
    unsigned long ode_seed = 0;    // ODE's random seed (QuickStep's row order) at that step
    // effort welding: the welds the world was rebuilt with, and each hinge's calm steps
    // (both depend on the state, not only on the references)
    std::vector<char> welded;
    std::vector<int64_t> calm;
  };

  explicit PrefixCache(size_t capacity) : capacity_(capacity) {}
  size_t capacity() const;
  void set_capacity(size_t entries);
  std::shared_ptr<const Entry> find(const Key& key);
  void store(const Key& key, std::shared_ptr<const Entry> entry);
  void count(bool resumed, int64_t steps_skipped);
  PrefixCacheStats stats() const;
  void clear();

 private:
  void evict_locked();
  using Item = std::pair<Key, std::shared_ptr<const Entry>>;
  mutable std::mutex mutex_;
  size_t capacity_;
  std::list<Item> lru_;  // most recently used first
  std::unordered_map<Key, std::list<Item>::iterator, KeyHash> index_;
  PrefixCacheStats stats_;
};

class Simulator {
 public:
  // standby: n_dof angles (rad) held during settling and by joints outside every group.
  // settle_time: seconds the robot stands in standby (from drop_height above the floor:
  // its lowest box corner, m) before the state every episode starts from is taken.
  Simulator(RobotModel model, PhysicsParams physics, std::vector<double> kp, std::vector<double> kd,
            std::vector<double> standby, double settle_time, unsigned long seed, double drop_height = 0.001);

  // refs: n_steps x n_dof reference angles (rad), row-major; row i is the reference at
  // time i * dt. Pd servos aim at row i during step i; high-gain joints reach row i + 1
  // at the end of step i (the last row is held in the last step).
  EpisodeResult run_reference(const double* refs, int64_t n_steps, const EpisodeSettings& settings) const;

  void validate_settings(const EpisodeSettings& settings) const;

  const RobotModel& model() const { return model_; }
  const PhysicsParams& physics() const { return physics_; }
  const std::vector<double>& standby() const { return standby_; }
  const std::vector<BodyState>& initial_state() const { return initial_state_; }
  int n_geoms() const { return n_geoms_; }
  std::vector<std::string> geom_names() const;

  // The prefix cache (see PrefixCache): episode states stored to start later episodes
  // from. It changes no result, only how many steps are simulated again. Entries of
  // about 5 kB each; 0 turns it off. Copies of a Simulator share it.
  static constexpr size_t kDefaultPrefixCacheEntries = 8192;
  void set_prefix_cache_capacity(size_t entries) { prefix_cache_->set_capacity(entries); }
  size_t prefix_cache_capacity() const { return prefix_cache_->capacity(); }
  PrefixCacheStats prefix_cache_stats() const { return prefix_cache_->stats(); }
  void clear_prefix_cache() { prefix_cache_->clear(); }

 private:
  RobotModel model_;
  PhysicsParams physics_;
  std::vector<double> kp_, kd_, standby_;
  unsigned long seed_;
  std::vector<BodyState> initial_state_;
  std::vector<double> initial_q_;  // joint angles of initial_state_ (rad)
  int n_geoms_ = 0;
  std::shared_ptr<PrefixCache> prefix_cache_ = std::make_shared<PrefixCache>(kDefaultPrefixCacheEntries);
};

}  // namespace evohum
