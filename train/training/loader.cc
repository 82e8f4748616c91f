#include "train/training/loader.h"

#include <chrono>

#include "render/util/random.h"
#include "render/util/seeds.h"

namespace rdpn::train {

Batch Batch::to(const torch::Device& device) const {
  if (input.rgb.device() == device) return *this;
  const auto move = [&](const torch::Tensor& t) { return t.defined() ? t.to(device) : t; };
  Batch b;
  b.index = index;
  b.input = input_to(input, device);
  b.targets = {move(targets.mask),     move(targets.region), move(targets.coord),
               move(targets.rot_allo), move(targets.site),   move(targets.obj_row)};
  b.t_mm = move(t_mm);
  b.k_org = move(k_org);
  b.box = move(box);
  return b;
}

torch::Tensor stack_samples(const std::vector<Sample>& samples, torch::Tensor Sample::*member) {
  std::vector<torch::Tensor> parts;
  parts.reserve(samples.size());
  for (const Sample& s : samples) parts.push_back(s.*member);
  return torch::stack(parts);
}

namespace {

// [B] int64: the object-table row of each sample.
torch::Tensor object_rows(const std::vector<Sample>& samples) {
  std::vector<int64_t> rows;
  for (const Sample& s : samples) rows.push_back(s.obj_row);
  return torch::tensor(rows, torch::kInt64);
}

}  // namespace

NetInput collate_inputs(const std::vector<Sample>& samples, const ObjectTable& objects) {
  NetInput input;
  input.rgb = stack_samples(samples, &Sample::rgb);
  input.xyz_fuse = stack_samples(samples, &Sample::xyz_fuse);
  input.xyz_out = stack_samples(samples, &Sample::xyz_out);
  input.uv = stack_samples(samples, &Sample::uv);
  const auto rows = object_rows(samples);
  input.anchors = objects.anchors_norm.index_select(0, rows);
  input.coord_frame = objects.coord_frame.index_select(0, rows);
  input.site_z_per_m = stack_samples(samples, &Sample::box).select(1, 2) / input.rgb.size(-1);
  return input;
}

Batch collate(const std::vector<Sample>& samples, const ObjectTable& objects, bool residual) {
  const auto stack = [&](torch::Tensor Sample::*member) { return stack_samples(samples, member); };
  Batch b;
  b.input = collate_inputs(samples, objects);
  b.targets.mask = stack(&Sample::mask);
  b.targets.region = stack(&Sample::region);
  b.targets.coord = residual ? stack(&Sample::residual) : stack(&Sample::coord);
  b.targets.rot_allo = stack(&Sample::rot_allo);
  b.targets.site = stack(&Sample::site);
  b.targets.obj_row = object_rows(samples);
  b.t_mm = stack(&Sample::t_mm);
  b.k_org = stack(&Sample::k_org);
  b.box = stack(&Sample::box);
  return b;
}

Loader::Loader(const Dataset& dataset, const SampleOptions& sample_options, bool residual,
               const LoaderOptions& options, int64_t first_batch)
    : dataset_(dataset),
      sample_options_(sample_options),
      residual_(residual),
      options_(options),
      next_(first_batch),
      next_to_make_(first_batch) {
  for (int i = 0; i < options_.threads; ++i) threads_.emplace_back([this] { work(); });
}

Loader::~Loader() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  space_cv_.notify_all();
  ready_cv_.notify_all();
  for (auto& t : threads_) t.join();
}

size_t Loader::position(int64_t sample) const {
  const int64_t n = static_cast<int64_t>(dataset_.size());
  const int64_t epoch = sample / n, offset = sample % n;
  std::lock_guard<std::mutex> lock(permutation_mutex_);
  auto it = permutations_.find(epoch);
  if (it == permutations_.end()) {
    // Fisher-Yates with the epoch's own generator.
    std::vector<uint32_t> order(n);
    for (int64_t i = 0; i < n; ++i) order[i] = static_cast<uint32_t>(i);
    Rng rng = seeds::epoch_order(options_.seed, epoch);
    for (int64_t i = n - 1; i > 0; --i)
      std::swap(order[i], order[rng.uniform_int(0, static_cast<int>(i))]);
    if (permutations_.size() > 4) permutations_.erase(permutations_.begin());
    it = permutations_.emplace(epoch, std::move(order)).first;
  }
  return it->second[offset];
}

Batch Loader::make(int64_t index) const {
  std::vector<Sample> samples;
  for (int i = 0; i < options_.batch_size; ++i) {
    const int64_t g = (index * options_.shards + options_.shard) * options_.batch_size + i;
    Rng rng = seeds::training_sample(options_.seed, g);
    if (options_.random_rotations)
      samples.push_back(dataset_.random_pose_sample(position(g), sample_options_, rng));
    else
      samples.push_back(
          dataset_.sample(position(g), sample_options_, options_.train ? &rng : nullptr));
  }
  Batch b = collate(samples, dataset_.objects(), residual_);
  b.index = index;
  return b;
}

void Loader::work() {
  while (true) {
    int64_t index = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      space_cv_.wait(lock, [&] { return stop_ || next_to_make_ < next_ + options_.prefetch; });
      if (stop_) return;
      index = next_to_make_++;
    }
    try {
      Batch b = make(index);
      std::lock_guard<std::mutex> lock(mutex_);
      ready_.emplace(index, std::move(b));
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::current_exception();
    }
    ready_cv_.notify_all();
  }
}

Batch Loader::next() {
  const auto start = std::chrono::steady_clock::now();
  if (threads_.empty()) {
    Batch b = make(next_++);
    wait_seconds_ +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return b;
  }
  std::unique_lock<std::mutex> lock(mutex_);
  ready_cv_.wait(lock, [&] { return error_ || ready_.count(next_); });
  wait_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (error_ && !ready_.count(next_)) std::rethrow_exception(error_);
  Batch b = std::move(ready_.at(next_));
  ready_.erase(next_);
  ++next_;
  lock.unlock();
  space_cv_.notify_all();
  return b;
}

}  // namespace rdpn::train
