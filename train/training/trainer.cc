#include "train/training/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include "render/util/atomic_file.h"
#include "render/util/error.h"
#include "render/util/progress.h"
#include "render/util/seeds.h"
#include "train/model/net.h"
#include "train/model/precision.h"
#include "train/model/torch_threads.h"
#include "train/training/checkpoint.h"
#include "train/training/dataset.h"
#include "train/training/head_maps.h"
#include "train/training/loader.h"
#include "train/training/loss_plot.h"
#include "train/training/optimizer.h"
#include "train/training/tensor_checksum.h"

namespace rdpn::train {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

const char* const kTerms[] = {"mask", "region", "coord", "rot", "centroid", "z", "total"};

struct LogRow {
  int64_t step = 0;
  double lr = 0;
  std::map<std::string, double> losses;
  double samples_per_second = 0, data_wait_share = 0;
  double wall_seconds =
      0;  // training wall time since the run began (a resumed run goes on counting)
};

std::string csv_header() {
  std::string h = "step,lr";
  for (const char* t : kTerms) h += std::string(",") + t;
  return h + ",samples_per_s,data_wait_share,wall_s\n";
}

std::string csv_line(const LogRow& r) {
  std::ostringstream s;
  s.precision(9);
  s << r.step << "," << r.lr;
  for (const char* t : kTerms) {
    s << ",";
    const auto it = r.losses.find(t);
    if (it != r.losses.end()) s << it->second;
  }
  s << "," << r.samples_per_second << "," << r.data_wait_share << "," << r.wall_seconds << "\n";
  return s.str();
}

// Rows of an existing log.csv up to `last_step` (a resumed run continues after them).
std::vector<LogRow> read_log(const fs::path& file, int64_t last_step) {
  std::vector<LogRow> rows;
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (cells.size() < 2 + std::size(kTerms)) continue;
    LogRow r;
    r.step = std::stoll(cells[0]);
    if (r.step > last_step) break;
    r.lr = std::stod(cells[1]);
    for (size_t i = 0; i < std::size(kTerms); ++i)
      if (!cells[2 + i].empty()) r.losses[kTerms[i]] = std::stod(cells[2 + i]);
    if (cells.size() > 2 + std::size(kTerms)) r.samples_per_second = std::stod(cells[9]);
    if (cells.size() > 3 + std::size(kTerms)) r.data_wait_share = std::stod(cells[10]);
    if (cells.size() > 4 + std::size(kTerms)) r.wall_seconds = std::stod(cells[11]);
    rows.push_back(r);
  }
  return rows;
}

void write_log_and_plot(const fs::path& dir, const std::vector<LogRow>& rows) {
  std::string csv = csv_header();
  std::vector<int64_t> steps;
  std::vector<LossSeries> series;
  for (const char* t : kTerms) series.push_back({t, {}});
  for (const auto& r : rows) {
    csv += csv_line(r);
    steps.push_back(r.step);
    for (auto& s : series) {
      const auto it = r.losses.find(s.name);
      s.values.push_back(it == r.losses.end() ? 0.0 : it->second);
    }
  }
  write_file_atomic(dir / "log.csv", csv);
  write_loss_plot(dir / "losses.png", steps, series);
}

// The stored configuration must describe the same training apart from how the run is executed.
void check_resumable(const TrainConfig& current, const CheckpointInfo& info,
                     const ObjectTable& objects, const fs::path& file) {
  TrainConfig stored = parse_config(info.config_yaml, file.string() + ": config");
  const RunConfig keep = stored.run;
  stored.run = current.run;
  stored.run.seed = keep.seed;
  stored.run.batch_size = keep.batch_size;
  if (config_to_yaml(stored) != config_to_yaml(current))
    throw_input_error(file.string(), "config",
                      "the configuration of this run (only train.steps, threads, intervals, out, "
                      "device and precision may change on --resume)",
                      "a different one");
  if (info.anchors_hash != objects.anchors_hash || info.models_hash != objects.models_hash)
    throw_input_error(file.string(), "anchors_hash / models_hash",
                      "the anchors and models of this data set", "others");
}

// --resume continues exactly only with the world size that wrote the checkpoint.
void check_world_size(const CheckpointInfo& info, const WorldOptions& world, const fs::path& file) {
  if (info.world_size == world.world_size) return;
  throw_input_error(file.string(), "world_size",
                    std::to_string(info.world_size) +
                        " processes, as the run that wrote it (a resumed run continues exactly "
                        "only with the same world size)",
                    std::to_string(world.world_size) + " (WORLD_SIZE / --nproc)");
}

// Each rank takes an equal share of every global batch, in train.micro_batches equal parts.
void check_batches_divide(const TrainConfig& config, const WorldOptions& world) {
  const int parts = world.world_size * config.run.micro_batches;
  const auto check = [&](const char* key, int batch) {
    if (batch % parts == 0) return;
    throw_input_error(
        "the configuration", key,
        "a multiple of world size x train.micro_batches = " + std::to_string(world.world_size) +
            " x " + std::to_string(config.run.micro_batches) +
            " (the global batch is split over the ranks and micro-batches)",
        std::to_string(batch));
  };
  check("train.batch_size", config.run.batch_size);
  if (config.head.steps > 0) check("head.batch_size", config.head.batch_size);
}

}  // namespace

namespace {

// One phase of training: the head alone on exact maps (steps 1..head.steps), then the whole
// network end to end (the next train.steps). Steps are counted over both phases.
struct Phase {
  bool head = false;
  int64_t first = 0, last = 0;  // global steps before its first update / of its last update
  int batch_size = 8;
  double lr = 1e-4;
  ScheduleOptions schedule;
  const char* name = "fit";
};

std::vector<Phase> phases_of(const TrainConfig& config) {
  std::vector<Phase> phases;
  if (config.head.steps > 0) {
    Phase head;
    head.head = true;
    head.first = 0;
    head.last = config.head.steps;
    head.batch_size = config.head.batch_size;
    head.lr = config.head.lr;
    head.schedule = config.schedule;
    head.schedule.warmup_steps = config.head.warmup_steps;
    head.name = "head";
    phases.push_back(head);
  }
  Phase full;
  full.first = config.head.steps;
  full.last = config.head.steps + config.run.steps;
  full.batch_size = config.run.batch_size;
  full.lr = config.optim.lr;
  full.schedule = config.schedule;
  phases.push_back(full);
  return phases;
}

// What a phase updates: the head alone; everything; or, with head.freeze, everything but the head
// (the pose losses still reach the decoder through it).
std::vector<torch::Tensor> phase_parameters(RdpnNet& net, const Phase& phase, bool freeze_head) {
  if (phase.head) return net->pose_head_parameters();
  std::vector<torch::Tensor> all = net->parameters();
  if (!freeze_head) return all;
  const std::vector<torch::Tensor> head = net->pose_head_parameters();
  std::vector<torch::Tensor> rest;
  for (const torch::Tensor& p : all) {
    const bool in_head =
        std::any_of(head.begin(), head.end(), [&](const torch::Tensor& h) { return h.is_same(p); });
    if (!in_head) rest.push_back(p);
  }
  return rest;
}

RandomPoseOptions random_pose_options(const HeadPhaseConfig& head) {
  RandomPoseOptions o;
  o.occluders = head.occluders;
  o.render = head.render == "frame"  ? HeadRender::kFrame
             : head.render == "crop" ? HeadRender::kCrop
                                     : HeadRender::kSparse;
  o.depth_noise = head.depth_noise == "time_of_flight" ? DepthNoiseModel::time_of_flight()
                  : head.depth_noise == "none"         ? DepthNoiseModel::none()
                                                       : DepthNoiseModel::structured_light();
  return o;
}

torch::Device training_device(const RunConfig& run) {
  if (run.device != "cuda") return torch::Device(torch::kCPU);
#ifndef RDPN_TRAIN_CUDA
  throw_input_error("", "train.device", "cpu (this build has RDPN_TRAIN_CUDA off)", "cuda");
#else
  if (!torch::cuda::is_available())
    throw_input_error("", "train.device", "cpu, or cuda with a CUDA LibTorch and a GPU", "cuda");
  return torch::Device(torch::kCUDA);
#endif
}

}  // namespace

namespace {

// Throughput over the steps since the last log line.
struct Interval {
  Clock::time_point start = Clock::now();
  double wait_seconds = 0;
  int64_t steps = 0;
};

// One fit: the run folder, the data, the network and its optimiser, the step count and the log.
// start() or resume() first, then run_phase() for each phase in order.
class TrainingRun {
 public:
  TrainingRun(const TrainConfig& config, const FitOptions& options, DataParallel& parallel)
      : config_(config),
        options_(options),
        parallel_(parallel),
        world_(parallel.world()),
        device_(training_device(config.run)),
        precision_(parse_precision(config.run.precision, "train.precision")),
        dir_(config.run.out),
        checkpoint_file_(dir_ / "checkpoint.pt"),
        dataset_(config.data, config.object_table_options()),
        phases_(phases_of(config)) {
    if (config.head.steps > 0 && config.head.random_rotations)
      dataset_.enable_random_poses(random_pose_options(config.head));
    torch::manual_seed(config.run.seed);
    net_ = RdpnNet(config.model);
    net_->to(device_);
    net_->train();
    std::vector<torch::Tensor> state = net_->parameters();
    for (const torch::Tensor& b : net_->buffers()) state.push_back(b);
    parallel_.broadcast_from_root(state, "taking rank 0's initial parameters");
    const ObjectTable& objects = dataset_.objects();
    neighbours_ = neighbour_anchors(objects);
    info_.config_yaml = config_to_yaml(config);
    info_.anchors_hash = objects.anchors_hash;
    info_.models_hash = objects.models_hash;
    info_.world_size = world_.world_size;
    for (const auto& entry : objects.entries) info_.obj_ids.push_back(entry.obj_id);
  }

  const std::vector<Phase>& phases() const { return phases_; }
  /// Seconds spent in the data-parallel collectives so far (0 for one process).
  double collective_seconds() const { return collective_seconds_; }
  int64_t step() const { return step_; }
  const fs::path& checkpoint_file() const { return checkpoint_file_; }

  /// A new run: refuses a folder that holds a checkpoint.
  void start() {
    if (fs::exists(checkpoint_file_)) {
      throw_input_error(checkpoint_file_.string(), "", "no checkpoint (use --resume to continue)",
                        "an existing checkpoint");
    }
    if (world_.is_root()) write_file_atomic(dir_ / "config.yaml", info_.config_yaml);
  }

  /// Continues from the checkpoint: the same configuration (check_resumable), its step, network,
  /// optimiser of the phase it was written in, and log.
  void resume() {
    const CheckpointInfo stored = read_checkpoint_info(checkpoint_file_);
    check_resumable(config_, stored, dataset_.objects(), checkpoint_file_);
    check_world_size(stored, world_, checkpoint_file_);
    step_ = stored.step;
    const Phase& saved = *std::find_if(phases_.begin(), phases_.end(),
                                       [&](const Phase& p) { return step_ <= p.last; });
    optimizer_ = make_optimizer(saved);
    load_checkpoint(checkpoint_file_, net_, optimizer_.get());
    log_ = read_log(dir_ / "log.csv", step_);
    if (!log_.empty()) wall_before_ = log_.back().wall_seconds;
    if (world_.is_root()) write_file_atomic(dir_ / "config.yaml", info_.config_yaml);
  }

  /// The updates of `phase` up to global step `last` (this run's end), with log lines and
  /// checkpoints; appends each step's total loss to result.total_losses.
  void run_phase(const Phase& phase, int64_t last, FitResult& result, double& samples,
                 double& waited) {
    if (step_ >= phase.last || step_ >= last) return;
    if (step_ == phase.first || !optimizer_) optimizer_ = make_optimizer(phase);
    // One loader per micro-batch: shard rank * K + m of W * K (loader.h).
    const int micro = config_.run.micro_batches;
    std::vector<std::unique_ptr<Loader>> loaders;
    for (int m = 0; m < micro; ++m) {
      loaders.push_back(std::make_unique<Loader>(dataset_, phase_samples(phase),
                                                 config_.model.residual, loader_options(phase, m),
                                                 step_ - phase.first));
    }
    Interval interval;
    const int64_t phase_last = std::min(phase.last, last);
    std::optional<Progress> bar;
    if (options_.progress && world_.is_root()) bar.emplace(phase.name, phase.last, "steps", step_);
    while (step_ < phase_last) {
      const double lr =
          learning_rate(phase.lr, phase.schedule, step_ - phase.first, phase.last - phase.first);
      optimizer_->zero_grad();
      const auto collectives_start = Clock::now();
      if (world_.distributed()) {  // rank 0's BatchNorm running statistics (DDP's buffers)
        parallel_.broadcast_from_root(net_->buffers(), "taking rank 0's buffers");
      }
      collective_seconds_ +=
          std::chrono::duration<double>(Clock::now() - collectives_start).count();
      LossTerms terms;
      for (int m = 0; m < micro; ++m) {
        Loader& loader = *loaders[static_cast<size_t>(m)];
        const double wait_before = loader.wait_seconds();
        const Batch batch = loader.next().to(device_);
        interval.wait_seconds += loader.wait_seconds() - wait_before;
        LossTerms part = losses(phase, batch, world_.rank * micro + m);
        if (micro == 1) {
          part.total.backward();
          terms = part;
          break;
        }
        (part.total / micro).backward();  // the mean of the micro-batches' gradients
        add_detached(part, micro, terms);
      }
      const auto reduce_start = Clock::now();
      parallel_.average_gradients(optimizer_parameters_);
      average_over_ranks(terms);
      collective_seconds_ += std::chrono::duration<double>(Clock::now() - reduce_start).count();
      const double total = terms.total.item<double>();
      if (!std::isfinite(total)) stop_on_non_finite(terms, bar);
      optimizer_->step(lr);
      ++step_;
      ++interval.steps;
      if (bar) bar->advance();
      samples += phase.batch_size;  // the global batch
      result.total_losses.push_back(total);
      if (step_ % config_.run.log_every == 0 || step_ == phase_last) {
        log_line(phase, lr, terms, total, interval, bar);
        check_ranks_agree();
      }
      // A checkpoint at every interval, at the end of this run and at the end of the head phase;
      // a kept one at every train.keep_every.
      const bool keep = config_.run.keep_every > 0 && step_ % config_.run.keep_every == 0;
      if (step_ % config_.run.checkpoint_every == 0 || step_ == last || step_ == phase.last || keep)
        save(keep);
    }
    for (const auto& loader : loaders) waited += loader->wait_seconds();
  }

 private:
  std::unique_ptr<Optimizer> make_optimizer(const Phase& phase) {
    OptimizerOptions o = config_.optim;
    o.lr = phase.lr;
    optimizer_parameters_ = phase_parameters(net_, phase, config_.head.freeze);
    return std::make_unique<Optimizer>(optimizer_parameters_, o);
  }

  // Data-parallel ranks must hold bitwise the same parameters after every update (the same
  // averaged gradients, the same optimiser): checked at every log line (BatchNorm's running
  // statistics are each rank's until the next step takes rank 0's).
  void check_ranks_agree() {
    if (!world_.distributed()) return;
    if (parallel_.same_on_every_rank(parameter_checksum(*net_), "comparing the parameters")) return;
    throw Error("rank " + std::to_string(world_.rank) +
                ": the parameters of the ranks differ after step " + std::to_string(step_) +
                " (data-parallel training diverged)");
  }

  // Adds part / parts (detached) to `sum`, term by term.
  static void add_detached(LossTerms& part, int parts, LossTerms& sum) {
    std::vector<torch::Tensor*> from = part.tensors(), to = sum.tensors();
    if (to.empty()) {
      sum = part;
      for (torch::Tensor* t : sum.tensors()) *t = t->detach() / parts;
      return;
    }
    for (size_t i = 0; i < from.size() && i < to.size(); ++i)
      *to[i] = *to[i] + from[i]->detach() / parts;
  }

  // The loss terms (detached values) become their means over the ranks, so that every rank logs,
  // and stops on a non-finite loss, alike. One process: as they are.
  void average_over_ranks(LossTerms& terms) {
    if (!world_.distributed()) return;
    std::vector<torch::Tensor> values;
    for (torch::Tensor* t : terms.tensors()) {
      *t = t->detach().to(torch::kCPU, torch::kDouble).reshape({1});
      values.push_back(*t);
    }
    parallel_.average(values, "averaging the losses");
  }

  // The head phase reads no colour, and makes its own corruption (head_maps.h): no augmentation.
  SampleOptions phase_samples(const Phase& phase) const {
    SampleOptions samples = config_.sample_options();
    if (phase.head) samples.augment.enabled = false;
    return samples;
  }

  // The loader of micro-batch `micro` of this rank: shard rank * K + micro of W * K.
  LoaderOptions loader_options(const Phase& phase, int micro) const {
    const int parts = config_.run.micro_batches;
    LoaderOptions o;
    o.batch_size = phase.batch_size / (world_.world_size * parts);
    o.shard = world_.rank * parts + micro;
    o.shards = world_.world_size * parts;
    o.threads = config_.run.loader_threads;
    o.prefetch = config_.run.prefetch;
    o.seed = phase.head ? seeds::head_phase_stream(config_.run.seed) : config_.run.seed;
    o.random_rotations = phase.head && config_.head.random_rotations;
    return o;
  }

  // The head phase: the pose losses of the head on the batch's corrupted exact maps. End to end:
  // every loss of the whole network. `shard` is the batch's part of the step's global batch
  // (rank x micro-batches + micro-batch; 0 for one process in one pass).
  LossTerms losses(const Phase& phase, const Batch& batch, int shard) {
    const ObjectTable& objects = dataset_.objects();
    if (!phase.head) {
      const NetOutput out = forward_in(net_, batch.input, precision_);
      LossTerms terms = rdpn_losses(out, batch.targets, objects, config_.loss);
      if (config_.head.exact_weight > 0) {
        terms.total =
            terms.total + config_.head.exact_weight * exact_map_losses(batch, shard).total;
      }
      return terms;
    }
    return exact_map_losses(batch, shard);
  }

  // The pose losses of the head alone on the batch's exact maps, corrupted (head_maps.h); each
  // shard of a step corrupts from its own seed, so the corruption does not depend on how the
  // global batch is split over processes and micro-batches (beyond the split itself).
  LossTerms exact_map_losses(const Batch& batch, int shard) {
    const HeadMaps maps =
        make_head_maps(batch.targets, batch.input, neighbours_, config_.model.residual,
                       config_.head.maps, seeds::shard_seed(config_.run.seed, shard), step_);
    NetOutput out;
    predict_pose_in(net_, maps.maps, maps.input, &out, precision_);
    return pose_losses(out, batch.targets, dataset_.objects(), config_.loss);
  }

  [[noreturn]] void stop_on_non_finite(const LossTerms& terms, std::optional<Progress>& bar) {
    std::ostringstream what;
    for (const auto& [name, value] : terms.values()) what << name << " " << value << " ";
    if (bar) bar->finish();
    if (world_.is_root()) write_log_and_plot(dir_, log_);
    throw Error(input_error(dir_.string(), "step " + std::to_string(step_ + 1), "a finite loss",
                            what.str()) +
                "; the run stopped, the last good checkpoint is " +
                (fs::exists(checkpoint_file_)
                     ? checkpoint_file_.string() + " (step " +
                           std::to_string(read_checkpoint_info(checkpoint_file_).step) + ")"
                     : std::string("none (no checkpoint was written yet)")));
  }

  void log_line(const Phase& phase, double lr, const LossTerms& terms, double total,
                Interval& interval, std::optional<Progress>& bar) {
    const double seconds = std::chrono::duration<double>(Clock::now() - interval.start).count();
    LogRow row;
    row.step = step_;
    row.lr = lr;
    for (const auto& [name, value] : terms.values()) row.losses[name] = value;
    row.samples_per_second = interval.steps * phase.batch_size / std::max(seconds, 1e-9);
    row.data_wait_share = interval.wait_seconds / std::max(seconds, 1e-9);
    row.wall_seconds =
        wall_before_ + std::chrono::duration<double>(Clock::now() - started_).count();
    log_.push_back(row);
    if (bar) {
      char status[64];
      std::snprintf(status, sizeof(status), "loss %.4f, %.2f samples/s", total,
                    row.samples_per_second);
      bar->set_status(status);
    }
    interval = Interval();
  }

  void save(bool keep = false) {
    if (!world_.is_root()) return;
    info_.step = step_;
    save_checkpoint(checkpoint_file_, net_, *optimizer_, info_);
    if (keep) {  // the same bytes under the step's name, copied rather than serialised again
      const fs::path kept = dir_ / ("checkpoint-" + std::to_string(step_) + ".pt");
      write_atomic_with(kept, [&](const fs::path& temporary) {
        fs::copy_file(checkpoint_file_, temporary, fs::copy_options::overwrite_existing);
      });
    }
    write_log_and_plot(dir_, log_);
  }

  const TrainConfig& config_;
  const FitOptions& options_;
  DataParallel& parallel_;
  const WorldOptions world_;
  const torch::Device device_;
  const Precision precision_;  // of the forward passes (the losses and updates are fp32)
  const fs::path dir_;
  const fs::path checkpoint_file_;
  Dataset dataset_;
  const std::vector<Phase> phases_;
  RdpnNet net_{nullptr};
  torch::Tensor neighbours_;
  CheckpointInfo info_;
  std::unique_ptr<Optimizer> optimizer_;
  std::vector<torch::Tensor> optimizer_parameters_;  // what optimizer_ updates
  double collective_seconds_ = 0;
  int64_t step_ = 0;  // updates done, both phases
  std::vector<LogRow> log_;
  const Clock::time_point started_ = Clock::now();
  double wall_before_ = 0;  // wall_s of the log's last row when resumed
};

}  // namespace

FitResult fit(const TrainConfig& config, const FitOptions& options) {
  set_torch_threads(config.run.threads, config.run.interop_threads);
  check_batches_divide(config, options.world);
  ensure_writable_directory(config.run.out);
  if (options.world.is_root()) remove_stale_checkpoint_temporaries(config.run.out);
  DataParallel parallel(options.world);
  TrainingRun run(config, options, parallel);
  if (options.resume) {
    run.resume();
  } else {
    run.start();
  }
  FitResult result;
  result.first_step = run.step() + 1;
  result.checkpoint = run.checkpoint_file();
  const int64_t total_steps = run.phases().back().last;
  const int64_t last = options.stop_after >= 0
                           ? std::min(total_steps, run.step() + options.stop_after)
                           : total_steps;
  const auto start = Clock::now();
  double samples = 0, waited = 0;
  for (const Phase& phase : run.phases()) run.run_phase(phase, last, result, samples, waited);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  result.last_step = run.step();
  result.samples_per_second = samples / std::max(seconds, 1e-9);
  result.data_wait_share = waited / std::max(seconds, 1e-9);
  result.collective_share = run.collective_seconds() / std::max(seconds, 1e-9);
  return result;
}

}  // namespace rdpn::train
