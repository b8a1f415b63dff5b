// tetcast_bench: Google Benchmark's main, with the machine and the command
// line added to the context that heads every report (console and JSON), so
// a saved result says where and how it was made.
#include <chrono>
#include <fstream>
#include <string>
#include <thread>

#include <benchmark/benchmark.h>
#include <tbb/info.h>

#include "bench_common.hpp"

namespace {

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

// The TSC rate, so cycles/... counters can be turned into core cycles.
std::string tsc_ghz() {
  auto t0 = std::chrono::steady_clock::now();
  uint64_t c0 = tetcast::bench::cycles();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  uint64_t c1 = tetcast::bench::cycles();
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c1 == c0 ? "n/a" : std::to_string((c1 - c0) / s * 1e-9);
}

}  // namespace

int main(int argc, char** argv) {
  std::string command;
  for (int k = 0; k < argc; ++k) command += (k ? " " : "") + std::string(argv[k]);
  benchmark::AddCustomContext("cpu_model", cpu_model());
  benchmark::AddCustomContext("hardware_threads", std::to_string(std::thread::hardware_concurrency()));
  benchmark::AddCustomContext("tbb_threads", std::to_string(tbb::info::default_concurrency()));
  benchmark::AddCustomContext("tsc_ghz", tsc_ghz());
  benchmark::AddCustomContext("command", command);
  benchmark::AddCustomContext("data_dir", tetcast::bench::data_dir().string());

  tetcast::bench::register_packet_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
