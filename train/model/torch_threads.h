#pragma once
// LibTorch's thread pools, set once per process by every binary that runs the network.

namespace rdpn::train {

/// Sets LibTorch's intra-op and inter-op thread counts (the inter-op count only once per
/// process, before any parallel work; later calls keep the first value).
void set_torch_threads(int threads, int interop_threads);

}  // namespace rdpn::train
