// SPDX-License-Identifier: MIT
// The per-frame calls of the control stage allocate nothing (docs/style.md, "Real-time code"):
// IbvsLaw::compute on its normal and guarded paths, SpeedProfile::update, SafetyGate::admit.
// This binary replaces the global operator new to count allocations made while counting.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <numbers>
#include <vector>

#include "linenav/control/ibvs_law.hpp"
#include "linenav/control/safety_gate.hpp"
#include "linenav/control/speed_profile.hpp"
#include "paper_law.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace linenav::control {
namespace {

constexpr double pi = std::numbers::pi;

class Counting {
 public:
  Counting() {
    g_allocations = 0;
    g_counting = true;
  }
  ~Counting() { g_counting = false; }
  [[nodiscard]] long allocations() const { return g_allocations.load(); }
};

TEST(NoAllocation, TheCounterSeesAnAllocation) {
  Counting counting;
  std::vector<double>* v = new std::vector<double>(100);
  const long seen = counting.allocations();
  delete v;
  EXPECT_GE(seen, 2);
}

TEST(NoAllocation, IbvsLawComputeOnBothPaths) {
  IbvsParams p = paperLaw();
  p.j_a_min = 0.5;
  IbvsLaw law(p);
  std::vector<ImageLine> a;
  std::vector<ImageLine> N;
  for (int i = 0; i < 200; ++i) {
    a.push_back({0.001 * i, 0.002 * i});
    N.push_back({0.001 * i - 0.02, 0.002 * i});
  }
  const std::vector<ImageLine> ga{{0.10, 0.0}, {0.12, 0.0}, {0.08, 0.0}, {0.8, pi / 2 - 0.1}, {0.8, pi / 2 + 0.1}};
  const std::vector<ImageLine> gN{{0.07, 0.0}, {0.10, 0.0}, {0.055, 0.0}, {0.8, pi / 2 + 0.1}, {0.8, pi / 2 - 0.1}};
  IbvsStatus normal = IbvsStatus::invalid_input;
  IbvsStatus guarded = IbvsStatus::invalid_input;
  Counting counting;
  for (int k = 0; k < 100; ++k) {
    normal = law.compute(a, N, N).status;
    guarded = law.compute(ga, gN, gN).status;
  }
  const long allocations = counting.allocations();
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(normal, IbvsStatus::ok);
  EXPECT_EQ(guarded, IbvsStatus::guarded);
}

TEST(NoAllocation, IbvsLawComputeWithTheLateralTerm) {
  IbvsParams p = paperLaw();
  p.lateral_gain = 4.0;
  IbvsLaw law(p);
  std::vector<ImageLine> a;
  std::vector<ImageLine> N;
  std::vector<double> y_mid;
  // Lines through the principal point at 30-60 deg (usable by the lateral term) and vertical
  // lines (for eq. 14).
  for (int i = 0; i < 200; ++i) {
    const bool oblique = i % 2 == 0;
    const double theta = oblique ? 0.5 + 0.002 * i : 0.0;
    N.push_back({oblique ? 0.01 : -0.5 + 0.005 * i, theta});
    a.push_back({N.back().rho + 0.01, theta + (oblique ? 0.01 : 0.0)});
    y_mid.push_back(i % 4 == 0 ? 0.2 : -0.2);
  }
  std::size_t lateral_lines = 0;
  Counting counting;
  for (int k = 0; k < 100; ++k) lateral_lines = law.compute(a, N, N, y_mid).lateral_lines;
  const long allocations = counting.allocations();
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(lateral_lines, 100u);
}

TEST(NoAllocation, SpeedProfileAndSafetyGate) {
  SpeedProfile sp;
  SafetyGate gate;
  const core::Timestamp t0 = core::now();
  const core::Deadline deadline{t0, core::fromSeconds(1.0)};
  std::uint64_t passed = 0;
  Counting counting;
  for (int k = 0; k < 1000; ++k) {
    const core::VelocityCommand c = sp.update(0.2 * std::sin(0.01 * k), 1.0 / 6.0);
    passed += gate.admit(c, deadline, t0).passed() ? 1 : 0;
  }
  const long allocations = counting.allocations();
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(passed, 1000u);
}

}  // namespace
}  // namespace linenav::control
