// Per-call cost of the segment integrators (scalar). Inputs are drawn up
// front and cycled through, so that the branches see realistic variety.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "integration/integrator.hpp"

namespace tetcast {
namespace {

constexpr size_t kInputs = 4096;  // a power of two: cycled with a mask

// Optical depths of a piece: a = l tau_f drawn log-uniformly in [a_lo, a_hi],
// b = a * f with f uniform in [f_lo, f_hi] (f >= -1/2 keeps tau_b >= 0).
struct Regime {
  double a_lo, a_hi, f_lo, f_hi;
};
constexpr Regime kRegimes[] = {
    {1e-4, 0.04, -0.02, 0.02},  // 0: thin pieces (series)
    {0.1, 3, 0, 0},             // 1: constant attenuation
    {0.1, 3, 0.05, 2},          // 2: rising attenuation (erfcx)
    {0.1, 3, -0.5, -0.05},      // 3: falling attenuation (Dawson)
    {10, 1e4, -0.5, 2},         // 4: opaque
    {1e-3, 10, -0.5, 1},        // 5: mixed
};

struct PieceInput {
  ColorAttenuation front, back;
};

std::vector<PieceInput> piece_inputs(const Regime& r) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> log_a(std::log(r.a_lo), std::log(r.a_hi));
  std::uniform_real_distribution<double> frac(r.f_lo, r.f_hi), colour(0, 1);
  std::vector<PieceInput> in(kInputs);
  for (auto& p : in) {
    const double a = std::exp(log_a(rng)), b = a * frac(rng);
    p.front = {colour(rng), colour(rng), colour(rng), a};
    p.back = {colour(rng), colour(rng), colour(rng), std::max(0.0, a + 2 * b)};
  }
  return in;
}

void BM_IntegratePaper(benchmark::State& state) {
  auto in = piece_inputs(kRegimes[5]);
  size_t i = 0;
  for (auto _ : state) {
    RayColor acc;  // fresh per call: no dependency chain between calls
    const PieceInput& p = in[i++ & (kInputs - 1)];
    integrate_paper(p.front, p.back, 0.1, acc);
    benchmark::DoNotOptimize(acc);
  }
}
BENCHMARK(BM_IntegratePaper);

// Arg: the regime index above.
void BM_IntegrateLinearPiece(benchmark::State& state) {
  auto in = piece_inputs(kRegimes[state.range(0)]);
  size_t i = 0;
  for (auto _ : state) {
    RayColor acc;
    const PieceInput& p = in[i++ & (kInputs - 1)];
    integrate_linear_piece(p.front, p.back, 1.0, acc);
    benchmark::DoNotOptimize(acc);
  }
}
BENCHMARK(BM_IntegrateLinearPiece)->DenseRange(0, 5);

void BM_MeanTransmittance(benchmark::State& state) {
  auto in = piece_inputs(kRegimes[state.range(0)]);
  size_t i = 0;
  for (auto _ : state) {
    const PieceInput& p = in[i++ & (kInputs - 1)];
    benchmark::DoNotOptimize(mean_transmittance(p.front.a, 0.5 * (p.back.a - p.front.a)));
  }
}
BENCHMARK(BM_MeanTransmittance)->DenseRange(0, 5);

// Arg: the largest change of s along a segment; 1 rarely crosses a control
// point of the default function (spacing 63.75), 100 crosses one or two.
void BM_IntegrateExact(benchmark::State& state) {
  const TransferFunction tf = TransferFunction::default_function();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> s(0, 255), ds(-1, 1), len(0.01, 0.2);
  struct Segment {
    double s_front, s_back, length;
  };
  std::vector<Segment> in(kInputs);
  for (auto& seg : in) {
    seg.s_front = s(rng);
    seg.s_back = std::clamp(seg.s_front + state.range(0) * ds(rng), 0.0, 255.0);
    seg.length = len(rng);
  }
  size_t i = 0;
  for (auto _ : state) {
    RayColor acc;
    const Segment& seg = in[i++ & (kInputs - 1)];
    integrate_exact(tf, seg.s_front, seg.s_back, seg.length, 1.0, acc);
    benchmark::DoNotOptimize(acc);
  }
}
BENCHMARK(BM_IntegrateExact)->Arg(1)->Arg(100);

}  // namespace
}  // namespace tetcast
