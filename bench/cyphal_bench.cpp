// Cyphal/CAN: encode + decode of setpoint transfers (serialize, frames, reassembly,
// deserialize), in one thread, no bus. Items per second = setpoint transfers per second.
#include <benchmark/benchmark.h>

#include <array>

#include "apace/cyphal/messages.hpp"
#include "apace/cyphal/reassembler.hpp"
#include "apace/cyphal/transfer.hpp"

namespace cy = apace::cyphal;

static void BM_SetpointEncodeDecode(benchmark::State& state) {
  const int mtu = static_cast<int>(state.range(0));
  cy::Reassembler rx;
  cy::ReassemblerConfig c;
  c.subscriptions = {{cy::kDefaultSetpointSubjectId, 64}, {cy::kHeartbeatSubjectId, 12}};
  if (!rx.configure(c)) {
    state.SkipWithError("configure");
    return;
  }
  std::array<cy::CanFrame, 16> frames{};
  cy::SetpointNed sp;
  sp.position_ned_m = {1.0f, 2.0f, -3.0f};
  std::uint8_t buf[cy::kSetpointSize];
  std::uint8_t tid = 0;
  std::int64_t t = 0;
  std::uint64_t ok = 0;
  for (auto _ : state) {
    sp.sequence++;
    sp.timestamp_us = static_cast<std::uint64_t>(t);
    cy::serialize(sp, buf, sizeof(buf));
    const std::size_t n = cy::encode_transfer({2, cy::kDefaultSetpointSubjectId, 42, false}, tid, buf, sizeof(buf), mtu,
                                              frames.data(), frames.size());
    tid = static_cast<std::uint8_t>((tid + 1) & 31u);
    cy::Transfer tr;
    for (std::size_t k = 0; k < n; ++k) {
      frames[k].timestamp_us = t;
      if (rx.accept(frames[k], &tr) == cy::RxEvent::kTransfer) {
        cy::SetpointNed out;
        ok += cy::deserialize(tr.payload, tr.size, &out) ? 1 : 0;
        benchmark::DoNotOptimize(out);
      }
    }
    t += 10'000;
  }
  if (ok != static_cast<std::uint64_t>(state.iterations())) state.SkipWithError("lost transfers");
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SetpointEncodeDecode)->Arg(cy::kMtuFd)->Arg(cy::kMtuClassic)->ArgName("mtu");

BENCHMARK_MAIN();
