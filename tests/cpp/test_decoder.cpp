// The decoder against the chromosome contract (docs/decoding.md).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "decoder.hpp"

using evohum::DecodeParams;
using evohum::decode_chromosome;
using evohum::slot_directions;

namespace {

DecodeParams params(int64_t n_slots, int64_t steps_per_slot = 1) {
  DecodeParams p;
  p.n_slots = n_slots;
  p.steps_per_slot = steps_per_slot;
  p.dt = 0.001;
  p.speed = 0.27;
  return p;
}

std::vector<double> decode(std::vector<int64_t> t, std::vector<int64_t> p, const DecodeParams& params) {
  return decode_chromosome(t.data(), p.data(), static_cast<int64_t>(t.size()), params);
}

}  // namespace

TEST(Decoder, PaperExampleGivesUp3Down3Up3Down1) {
  // (0,1)(3,0)(6,1)(9,0) over 10 slots: the paper's Fig. 2.
  const std::vector<int64_t> t{0, 3, 6, 9}, p{1, 0, 1, 0};
  const auto d = slot_directions(t.data(), p.data(), 4, 10);
  EXPECT_EQ(d, (std::vector<int>{+1, +1, +1, -1, -1, -1, +1, +1, +1, -1}));
}

TEST(Decoder, GeneOrderCarriesNoMeaning) {
  const auto a = decode({0, 3, 6, 9}, {1, 0, 1, 0}, params(10, 7));
  const auto b = decode({9, 0, 6, 3}, {0, 1, 1, 0}, params(10, 7));
  EXPECT_EQ(a, b);
}

TEST(Decoder, SameTypeAsPreviousMeansStill) {
  // (0,0)(2,0)(4,1)(5,1): down 2, still 2, up 1, still to the end.
  const std::vector<int64_t> t{0, 2, 4, 5}, p{0, 0, 1, 1};
  const auto d = slot_directions(t.data(), p.data(), 4, 8);
  EXPECT_EQ(d, (std::vector<int>{-1, -1, 0, 0, +1, 0, 0, 0}));
}

TEST(Decoder, IntegratesSpeedPerStepAndStartsAtQ0) {
  auto pr = params(10, 100);
  pr.q0 = 0.2;
  const auto q = decode({0, 3, 6, 9}, {1, 0, 1, 0}, pr);
  ASSERT_EQ(q.size(), 1000u);
  EXPECT_DOUBLE_EQ(q[0], 0.2);
  const double w = 0.27 * 0.001;
  // Up 300 steps, down 300, up 300, down for the last 100 (first 99 changes counted).
  EXPECT_NEAR(q[300], 0.2 + 300 * w, 1e-12);
  EXPECT_NEAR(q[600], 0.2, 1e-12);
  EXPECT_NEAR(q[900], 0.2 + 300 * w, 1e-12);
  EXPECT_NEAR(q[999], 0.2 + 300 * w - 99 * w, 1e-12);
  for (size_t i = 1; i < q.size(); ++i) EXPECT_NEAR(std::fabs(q[i] - q[i - 1]), w, 1e-15);
}

TEST(Decoder, ClampsToTheJointRangeAndLeavesItAgain) {
  auto pr = params(4, 1000);  // 4 s
  pr.q0 = 0.0;
  pr.lower = -0.1;
  pr.upper = 0.3;
  const auto q = decode({0, 2}, {1, 0}, pr);  // up 2 s (0.54 rad), then down 2 s
  for (double x : q) {
    EXPECT_GE(x, -0.1);
    EXPECT_LE(x, 0.3);
  }
  EXPECT_DOUBLE_EQ(q[1999], 0.3);                  // saturated at the upper stop
  EXPECT_NEAR(q[2999], 0.3 - 999 * 0.00027, 1e-12);  // comes back at speed at once
  EXPECT_DOUBLE_EQ(q[3999], -0.1);
}

TEST(Decoder, Q0OutsideTheRangeIsClamped) {
  auto pr = params(2, 1);
  pr.q0 = 5.0;
  pr.upper = 1.0;
  EXPECT_DOUBLE_EQ(decode({0}, {0}, pr)[0], 1.0);
}

TEST(Decoder, RejectsEveryContractViolation) {
  const auto pr = params(10);
  auto expect_error = [&](std::vector<int64_t> t, std::vector<int64_t> p, const char* fragment,
                          DecodeParams q) {
    try {
      evohum::validate_chromosome(t.data(), p.data(), static_cast<int64_t>(t.size()),
                                  static_cast<int64_t>(p.size()), q);
      ADD_FAILURE() << "no error for " << fragment;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error({0, 3, 3}, {1, 0, 1}, "duplicate time 3", pr);
  expect_error({0, 10}, {1, 0}, "outside [0, 10)", pr);
  expect_error({0, -1}, {1, 0}, "outside [0, 10)", pr);
  expect_error({1, 4}, {1, 0}, "smallest time must be 0", pr);
  expect_error({0, 4}, {1, 2}, "type must be 0 or 1", pr);
  expect_error({0, 4}, {1}, "same length", pr);
  expect_error({}, {}, "at least one gene", pr);
  auto bad = pr;
  bad.steps_per_slot = 0;
  expect_error({0}, {1}, "steps_per_slot", bad);
  bad = pr;
  bad.lower = 1.0;
  bad.upper = 0.0;
  expect_error({0}, {1}, "lower <= upper", bad);
  bad = pr;
  bad.dt = std::nan("");
  expect_error({0}, {1}, "dt", bad);
}
