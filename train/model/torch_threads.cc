#include "train/model/torch_threads.h"

#include <torch/torch.h>

namespace rdpn::train {

void set_torch_threads(int threads, int interop_threads) {
  torch::set_num_threads(threads);
  static bool interop_set = false;
  if (!interop_set) {
    interop_set = true;
    try {
      at::set_num_interop_threads(interop_threads);
    } catch (const c10::Error&) {
      // Already fixed by earlier parallel work in this process: keep it.
    }
  }
}

}  // namespace rdpn::train
