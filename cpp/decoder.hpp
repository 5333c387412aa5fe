// Chromosome -> joint reference trajectory, the decoding contract of evohum
// (docs/decoding.md): genes (t_k, p_k) sorted by time give a motion direction per slot,
// and the reference integrates the primitive speed with clamping at the joint limits.
#pragma once
#include <cstdint>
#include <limits>
#include <vector>

namespace evohum {

struct DecodeParams {
  int64_t n_slots = 0;          // slots in the episode
  int64_t steps_per_slot = 0;   // physics steps per slot
  double dt = 0.0;              // physics step, s
  double speed = 0.0;           // primitive speed w, rad/s
  double q0 = 0.0;              // standby angle, rad
  double lower = -std::numeric_limits<double>::infinity();  // joint range, rad
  double upper = std::numeric_limits<double>::infinity();
};

// Throws std::invalid_argument naming the first violation of the contract:
// mismatched lengths, empty chromosome, times out of [0, n_slots), duplicate times,
// smallest time not 0, types other than 0/1, non-positive slot timing, bad range.
void validate_chromosome(const int64_t* times, const int64_t* types, int64_t length,
                         int64_t types_length, const DecodeParams& params);

// Motion direction (-1, 0, +1) of every slot; length n_slots. Assumes a valid chromosome.
std::vector<int> slot_directions(const int64_t* times, const int64_t* types, int64_t length,
                                 int64_t n_slots);

// Reference angles, one per physics step: n_slots * steps_per_slot values, rad.
// Validates first.
std::vector<double> decode_chromosome(const int64_t* times, const int64_t* types,
                                      int64_t length, const DecodeParams& params);

// Same, writing into out (n_slots * steps_per_slot values) without validation.
void decode_into(const std::vector<int>& directions, const DecodeParams& params, double* out);

}  // namespace evohum
