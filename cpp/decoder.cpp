#include "decoder.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

namespace evohum {

void validate_chromosome(const int64_t* times, const int64_t* types, int64_t length,
                         int64_t types_length, const DecodeParams& p) {
  using std::to_string;
  if (length != types_length)
    throw std::invalid_argument("times and types must have the same length, got " +
                                to_string(length) + " and " + to_string(types_length));
  if (length < 1) throw std::invalid_argument("a chromosome needs at least one gene, got 0");
  if (p.n_slots < 1) throw std::invalid_argument("n_slots must be >= 1, got " + to_string(p.n_slots));
  if (p.steps_per_slot < 1)
    throw std::invalid_argument("steps_per_slot must be >= 1, got " + to_string(p.steps_per_slot));
  if (!(std::isfinite(p.dt) && p.dt > 0)) throw std::invalid_argument("dt must be finite and > 0");
  if (!std::isfinite(p.speed)) throw std::invalid_argument("speed must be finite");
  if (!std::isfinite(p.q0)) throw std::invalid_argument("q0 must be finite");
  if (std::isnan(p.lower) || std::isnan(p.upper) || p.lower > p.upper)
    throw std::invalid_argument("joint range must satisfy lower <= upper, got [" +
                                std::to_string(p.lower) + ", " + std::to_string(p.upper) + "]");
  if (length > p.n_slots)
    throw std::invalid_argument("a chromosome of " + to_string(length) +
                                " genes cannot have distinct times in " + to_string(p.n_slots) +
                                " slots");
  std::vector<char> seen(static_cast<size_t>(p.n_slots), 0);
  int64_t smallest = p.n_slots;
  for (int64_t k = 0; k < length; ++k) {
    const int64_t t = times[k];
    if (t < 0 || t >= p.n_slots)
      throw std::invalid_argument("gene " + to_string(k) + ": time " + to_string(t) +
                                  " is outside [0, " + to_string(p.n_slots) + ")");
    if (seen[static_cast<size_t>(t)])
      throw std::invalid_argument("gene " + to_string(k) + ": duplicate time " + to_string(t));
    seen[static_cast<size_t>(t)] = 1;
    smallest = std::min(smallest, t);
    if (types[k] != 0 && types[k] != 1)
      throw std::invalid_argument("gene " + to_string(k) + ": type must be 0 or 1, got " +
                                  to_string(types[k]));
  }
  if (smallest != 0)
    throw std::invalid_argument("the smallest time must be 0 (post-processing guarantees it), got " +
                                to_string(smallest));
}

std::vector<int> slot_directions(const int64_t* times, const int64_t* types, int64_t length,
                                 int64_t n_slots) {
  std::vector<int64_t> order(static_cast<size_t>(length));
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int64_t a, int64_t b) { return times[a] < times[b]; });
  std::vector<int> directions(static_cast<size_t>(n_slots), 0);
  for (int64_t k = 0; k < length; ++k) {
    const int64_t gene = order[static_cast<size_t>(k)];
    int d;
    if (k == 0) {
      d = types[gene] == 1 ? +1 : -1;  // a joint never starts still
    } else {
      const int64_t previous = order[static_cast<size_t>(k - 1)];
      d = types[gene] == types[previous] ? 0 : (types[gene] == 1 ? +1 : -1);
    }
    const int64_t end = k + 1 < length ? times[order[static_cast<size_t>(k + 1)]] : n_slots;
    for (int64_t s = times[gene]; s < end; ++s) directions[static_cast<size_t>(s)] = d;
  }
  return directions;
}

void decode_into(const std::vector<int>& directions, const DecodeParams& p, double* out) {
  const double step = p.speed * p.dt;
  const int64_t n_steps = p.n_slots * p.steps_per_slot;
  double q = std::min(std::max(p.q0, p.lower), p.upper);
  for (int64_t i = 0; i < n_steps; ++i) {
    out[i] = q;
    const int d = directions[static_cast<size_t>(i / p.steps_per_slot)];
    q = std::min(std::max(q + step * d, p.lower), p.upper);
  }
}

std::vector<double> decode_chromosome(const int64_t* times, const int64_t* types, int64_t length,
                                      const DecodeParams& p) {
  validate_chromosome(times, types, length, length, p);
  std::vector<double> out(static_cast<size_t>(p.n_slots * p.steps_per_slot));
  decode_into(slot_directions(times, types, length, p.n_slots), p, out.data());
  return out;
}

}  // namespace evohum
