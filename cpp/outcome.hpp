// An episode's outcome, defined once for both engines: the torso's tilt, what makes a
// step a fall, and how a flight is counted against its limit. The ODE episode
// (episode.cpp) applies these per step; the MuJoCo engine applies the same functions to
// each chunk of its rollout through the binding (bindings.cpp: torso_tilt, fall_mask,
// flight_runs), so the two engines cannot disagree on what a fall or a flight is.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace evohum::outcome {

// The torso's tilt from vertical (rad), from the z component of its z axis in the world.
inline double torso_tilt(double up_z) { return std::acos(std::min(1.0, std::max(-1.0, up_z))); }

// Whether the state after a step is a fall: the torso tilted beyond max_torso_tilt, or
// a fall geom (fall_geoms[g]) touching the floor (contact(g)) or, with fall_clearance > 0,
// with its lowest point within the clearance of the floor (lowest_z(g), m). lowest_z is
// only called for a fall geom not in contact, so an engine computes no more than it needs.
template <class Contact, class LowestZ>
bool is_fall(double tilt, double max_torso_tilt, const std::vector<char>& fall_geoms, double fall_clearance,
             Contact contact, LowestZ lowest_z) {
  if (tilt > max_torso_tilt) return true;
  for (size_t g = 0; g < fall_geoms.size(); ++g)
    if (fall_geoms[g] && (contact(g) || (fall_clearance > 0 && lowest_z(g) < fall_clearance))) return true;
  return false;
}

// The run of steps with nothing on the floor after a step: one longer when airborne, else 0.
inline int64_t flight_run_after(int64_t run, bool airborne) { return airborne ? run + 1 : 0; }

// Whether a flight run breaks the limit (max_flight_steps < 0: no limit): the episode
// then ends as unstable, a jump that only the servos' unbounded torques allow.
inline bool breaks_flight_limit(int64_t run, int64_t max_flight_steps) {
  return max_flight_steps >= 0 && run > max_flight_steps;
}

}  // namespace evohum::outcome
