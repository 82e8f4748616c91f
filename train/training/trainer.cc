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
#include "train/model/torch_threads.h"
#include "train/training/checkpoint.h"
#include "train/training/dataset.h"
#include "train/training/head_maps.h"
#include "train/training/loader.h"
#include "train/training/loss_plot.h"
#include "train/training/optimizer.h"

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
};

std::string csv_header() {
  std::string h = "step,lr";
  for (const char* t : kTerms) h += std::string(",") + t;
  return h + ",samples_per_s,data_wait_share\n";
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
  s << "," << r.samples_per_second << "," << r.data_wait_share << "\n";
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
                      "the configuration of this run (only train.steps, threads, intervals, out "
                      "and device may change on --resume)",
                      "a different one");
  if (info.anchors_hash != objects.anchors_hash || info.models_hash != objects.models_hash)
    throw_input_error(file.string(), "anchors_hash / models_hash",
                      "the anchors and models of this data set", "others");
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

FitResult fit(const TrainConfig& config, const FitOptions& options) {
  const RunConfig& run = config.run;
  set_torch_threads(run.threads, run.interop_threads);
  const torch::Device device = training_device(run);
  const fs::path dir = run.out;
  ensure_writable_directory(dir);
  const fs::path checkpoint_file = dir / "checkpoint.pt";

  Dataset dataset(config.data, config.object_table_options());
  if (config.head.steps > 0 && config.head.random_rotations) dataset.enable_random_poses();
  const SampleOptions sample_options = config.sample_options();

  torch::manual_seed(run.seed);
  RdpnNet net(config.model);
  net->to(device);
  net->train();
  const std::string config_yaml = config_to_yaml(config);
  const std::vector<Phase> phases = phases_of(config);
  const int64_t total_steps = phases.back().last;
  const auto make_optimizer = [&](const Phase& phase) {
    OptimizerOptions o = config.optim;
    o.lr = phase.lr;
    return std::make_unique<Optimizer>(phase_parameters(net, phase, config.head.freeze), o);
  };

  int64_t step = 0;  // updates done, both phases
  std::vector<LogRow> log;
  std::unique_ptr<Optimizer> optimizer;
  if (options.resume) {
    const CheckpointInfo info = read_checkpoint_info(checkpoint_file);
    check_resumable(config, info, dataset.objects(), checkpoint_file);
    step = info.step;
    // The optimiser of the phase the checkpoint was written in (its last step's phase).
    const Phase& saved =
        *std::find_if(phases.begin(), phases.end(), [&](const Phase& p) { return step <= p.last; });
    optimizer = make_optimizer(saved);
    load_checkpoint(checkpoint_file, net, optimizer.get());
    log = read_log(dir / "log.csv", step);
  } else if (fs::exists(checkpoint_file)) {
    throw_input_error(checkpoint_file.string(), "", "no checkpoint (use --resume to continue)",
                      "an existing checkpoint");
  }
  write_file_atomic(dir / "config.yaml", config_yaml);

  const ObjectTable& objects = dataset.objects();
  const torch::Tensor neighbours = neighbour_anchors(objects);
  CheckpointInfo info;
  info.config_yaml = config_yaml;
  info.anchors_hash = objects.anchors_hash;
  info.models_hash = objects.models_hash;
  for (const auto& entry : objects.entries) info.obj_ids.push_back(entry.obj_id);
  const auto save = [&] {
    info.step = step;
    save_checkpoint(checkpoint_file, net, *optimizer, info);
    write_log_and_plot(dir, log);
  };

  FitResult result;
  result.first_step = step + 1;
  result.checkpoint = checkpoint_file;
  const int64_t last =
      options.stop_after >= 0 ? std::min(total_steps, step + options.stop_after) : total_steps;
  const auto start = Clock::now();
  double samples = 0, waited = 0;
  for (const Phase& phase : phases) {
    if (step >= phase.last || step >= last) continue;
    if (step == phase.first || !optimizer) optimizer = make_optimizer(phase);
    LoaderOptions loader_options;
    loader_options.batch_size = phase.batch_size;
    loader_options.threads = run.loader_threads;
    loader_options.prefetch = run.prefetch;
    loader_options.seed = phase.head ? seeds::head_phase_stream(run.seed) : run.seed;
    loader_options.random_rotations = phase.head && config.head.random_rotations;
    // The head phase reads no colour, and makes its own corruption (head_maps.h): no augmentation.
    SampleOptions phase_samples = sample_options;
    if (phase.head) phase_samples.augment.enabled = false;
    Loader loader(dataset, phase_samples, config.model.residual, loader_options,
                  step - phase.first);
    auto interval_start = Clock::now();
    double interval_wait = 0;
    int64_t interval_steps = 0;
    const int64_t phase_last = std::min(phase.last, last);
    std::optional<Progress> bar;
    if (options.progress) bar.emplace(phase.name, phase.last, "steps", step);
    while (step < phase_last) {
      const double wait_before = loader.wait_seconds();
      const Batch batch = loader.next().to(device);
      interval_wait += loader.wait_seconds() - wait_before;
      const double lr =
          learning_rate(phase.lr, phase.schedule, step - phase.first, phase.last - phase.first);
      optimizer->zero_grad();
      LossTerms terms;
      if (phase.head) {
        const HeadMaps maps =
            make_head_maps(batch.targets, batch.input, neighbours, config.model.residual,
                           config.head.maps, run.seed, step);
        NetOutput out;
        net->predict_pose(maps.maps, maps.input, &out);
        terms = pose_losses(out, batch.targets, objects, config.loss);
      } else {
        const NetOutput out = net->forward(batch.input);
        terms = rdpn_losses(out, batch.targets, objects, config.loss);
      }
      const double total = terms.total.item<double>();
      if (!std::isfinite(total)) {
        std::ostringstream what;
        for (const auto& [name, value] : terms.values()) what << name << " " << value << " ";
        if (bar) bar->finish();
        write_log_and_plot(dir, log);
        throw Error(input_error(dir.string(), "step " + std::to_string(step + 1), "a finite loss",
                                what.str()) +
                    "; the run stopped, the last good checkpoint is " +
                    (fs::exists(checkpoint_file)
                         ? checkpoint_file.string() + " (step " +
                               std::to_string(read_checkpoint_info(checkpoint_file).step) + ")"
                         : std::string("none (no checkpoint was written yet)")));
      }
      terms.total.backward();
      optimizer->step(lr);
      ++step;
      ++interval_steps;
      if (bar) bar->advance();
      samples += phase.batch_size;
      result.total_losses.push_back(total);

      const bool log_now = step % run.log_every == 0 || step == phase_last;
      if (log_now) {
        const double seconds = std::chrono::duration<double>(Clock::now() - interval_start).count();
        LogRow row;
        row.step = step;
        row.lr = lr;
        for (const auto& [name, value] : terms.values()) row.losses[name] = value;
        row.samples_per_second = interval_steps * phase.batch_size / std::max(seconds, 1e-9);
        row.data_wait_share = interval_wait / std::max(seconds, 1e-9);
        log.push_back(row);
        if (bar) {
          char status[64];
          std::snprintf(status, sizeof(status), "loss %.4f, %.2f samples/s", total,
                        row.samples_per_second);
          bar->set_status(status);
        }
        interval_start = Clock::now();
        interval_wait = 0;
        interval_steps = 0;
      }
      // A checkpoint at every interval, at the end of this run and at the end of the head phase.
      if (step % run.checkpoint_every == 0 || step == last || step == phase.last) save();
    }
    waited += loader.wait_seconds();
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  result.last_step = step;
  result.samples_per_second = samples / std::max(seconds, 1e-9);
  result.data_wait_share = waited / std::max(seconds, 1e-9);
  return result;
}

}  // namespace rdpn::train
