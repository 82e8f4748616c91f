// Training and inference throughput of the network presets on random tensors, the achieved
// GFLOP/s against a bare 3x3 convolution measured in the same run, and (with a BOP split) the
// share of step time `fit` spends waiting for data with the real loader.
//   rdpn_bench_train [--split DATASET/SPLIT] [--threads 2] [--batch 8] [--steps 3]
//                    [--presets cpu,paper] [--fit-steps 20] [--channels-last 0|1]
//                    [--decoder-channels N] [--decoder-conv-pairs N]
// With --precision-table 1, instead: one preset (--preset, default cpu) trained and run side by
// side in fp32, channels-last, bf16 autocast and channels-last + bf16 autocast (the bf16 ones as
// train.precision: bf16 runs them, train/model/precision.h), interleaved in rounds:
//   rdpn_bench_train --precision-table 1 [--rounds 3] [--threads 2] [--batch 8] [--steps 3]
//                    [--preset cpu] [--decoder-channels N] [--decoder-conv-pairs N]
// --decoder-channels / --decoder-conv-pairs (0: the preset's) override the preset's decoder, e.g.
// 128 and 2 as train/configs/lmo_driller.yaml.
#include <ATen/record_function.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "train/model/net.h"
#include "train/model/omp_wait_policy.h"
#include "train/model/precision.h"
#include "train/model/torch_threads.h"
#include "train/training/config.h"
#include "train/training/losses.h"
#include "train/training/optimizer.h"
#include "train/training/trainer.h"

namespace {
using namespace rdpn::train;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// --channels-last: the preset table's memory format.
bool g_channels_last = false;

/// `t` in channels-last memory format when `channels_last` and `t` is 4-D, else `t` itself.
torch::Tensor layout(const torch::Tensor& t, bool channels_last) {
  return channels_last && t.dim() == 4 ? t.contiguous(torch::MemoryFormat::ChannelsLast) : t;
}

torch::Tensor layout(const torch::Tensor& t) {
  return layout(t, g_channels_last);
}

/// Every parameter of `net` through layout(): the 4-D convolution weights change format.
void set_layout(RdpnNet& net, bool channels_last) {
  torch::NoGradGuard no_grad;
  for (auto& p : net->parameters()) p.set_data(layout(p.detach(), channels_last));
}

/// Decoder sizes that replace the preset's where non-zero (NetOptions::decoder_channels,
/// decoder_conv_pairs).
struct DecoderOverride {
  int channels = 0, conv_pairs = 0;
};

/// NetOptions::preset(name) with `decoder` applied; throws rdpn::Error if inconsistent.
NetOptions bench_options(const std::string& name, const DecoderOverride& decoder) {
  NetOptions o = NetOptions::preset(name);
  if (decoder.channels > 0) o.decoder_channels = decoder.channels;
  if (decoder.conv_pairs > 0) o.decoder_conv_pairs = decoder.conv_pairs;
  o.validate("rdpn_bench_train");
  return o;
}

// GFLOP/s of a bare 3x3 convolution, c -> c channels at s x s, batch b (forward).
double bare_conv_gflops(int b, int c, int s) {
  torch::NoGradGuard no_grad;
  auto conv = torch::nn::Conv2d(torch::nn::Conv2dOptions(c, c, 3).padding(1).bias(false));
  conv->weight.set_data(layout(conv->weight.detach()));
  const auto x = layout(torch::randn({b, c, s, s}));
  conv->forward(x);
  const int rounds = 5;
  const auto start = Clock::now();
  for (int i = 0; i < rounds; ++i) conv->forward(x);
  const double flops = 2.0 * b * c * c * 9.0 * s * s * rounds;
  return flops / seconds_since(start) / 1e9;
}

struct Synthetic {
  NetInput input;
  LossTargets targets;
  ObjectTable objects;
};

/// Random inputs and targets of batch `batch`; the 4-D inputs in channels-last format when
/// `channels_last`.
Synthetic synthetic_batch(const NetOptions& o, int batch, bool channels_last) {
  Synthetic s;
  s.input = zero_input(o, batch);
  s.input.rgb.uniform_();
  s.input.xyz_fuse.uniform_();
  s.input.xyz_out.uniform_();
  s.input.uv.uniform_();
  s.input.anchors.uniform_(-0.5, 0.5);
  for (auto* t : {&s.input.rgb, &s.input.xyz_fuse, &s.input.xyz_out, &s.input.uv})
    *t = layout(*t, channels_last);
  const int64_t m = o.output_size();
  s.targets.mask = (torch::rand({batch, 1, m, m}) > 0.5).to(torch::kFloat32);
  s.targets.region = torch::randint(0, o.anchors + 1, {batch, m, m}, torch::kInt64);
  s.targets.coord = torch::rand({batch, 3, m, m}) - 0.5;
  s.targets.rot_allo = torch::eye(3).repeat({batch, 1, 1});
  s.targets.site = torch::rand({batch, 3});
  s.targets.obj_row = torch::zeros({batch}, torch::kInt64);
  s.objects.points = torch::randn({1, 3000, 3}) * 0.3;
  s.objects.symmetries = torch::eye(3).view({1, 1, 3, 3});
  return s;
}

void bench_preset(const std::string& name, const NetOptions& o, int batch, int steps,
                  double conv_gflops) {
  torch::manual_seed(0);
  RdpnNet net(o);
  const double fwd_flops = forward_flops(net);
  const Synthetic data = synthetic_batch(o, batch, g_channels_last);
  if (g_channels_last) set_layout(net, true);
  Optimizer optimizer(net->parameters(), OptimizerOptions{});
  net->train();
  const auto train_step = [&] {
    optimizer.zero_grad();
    const auto terms = rdpn_losses(net->forward(data.input), data.targets, data.objects, {});
    terms.total.backward();
    optimizer.step(1e-4);
  };
  // Warm-up: the first steps allocate and create the kernels' primitives.
  for (int i = 0; i < 2; ++i) train_step();
  auto start = Clock::now();
  for (int i = 0; i < steps; ++i) train_step();
  const double train_rate = steps * batch / seconds_since(start);
  net->eval();
  double infer_rate = 0;
  {
    torch::NoGradGuard no_grad;
    net->forward(data.input);
    start = Clock::now();
    for (int i = 0; i < steps; ++i) net->forward(data.input);
    infer_rate = steps * batch / seconds_since(start);
  }
  // Training costs about 3 forward passes (forward + backward to inputs and to weights).
  const double train_gflops = 3 * fwd_flops * train_rate / 1e9;
  const double infer_gflops = fwd_flops * infer_rate / 1e9;
  std::printf("| %s | %.1f | %.2f | %.1f (%.0f %%) | %.2f | %.1f (%.0f %%) |\n", name.c_str(),
              fwd_flops / 1e9, train_rate, train_gflops, 100 * train_gflops / conv_gflops,
              infer_rate, infer_gflops, 100 * infer_gflops / conv_gflops);
  std::fflush(stdout);
}

// ---- --precision-table 1: one preset in fp32, channels-last, bf16 autocast and both ----

/// One way of running the network: the memory format of weights and 4-D inputs, and whether its
/// forward pass runs in bf16 (train/model/precision.h: CPU autocast, GroupNorm in fp32; plain
/// CPU autocast fails in LibTorch 1.13 on the pose head's GroupNorms).
struct Variant {
  const char* name;
  bool channels_last;
  Precision precision;
};

constexpr Variant kVariants[] = {{"fp32", false, Precision::kFp32},
                                 {"channels-last", true, Precision::kFp32},
                                 {"bf16 autocast", false, Precision::kBf16},
                                 {"channels-last + bf16 autocast", true, Precision::kBf16}};

/// How far outputs lie from reference outputs.
struct Deviation {
  double max_abs_diff = 0, max_abs_reference = 0;
};

/// Largest |a[i] - b[i]| over the i where a[i] is defined (b[i] then is too, of its shape), and
/// the largest |b[i]| over the same.
Deviation deviation(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  Deviation d;
  for (size_t i = 0; i < a.size(); ++i) {
    if (!a[i].defined()) continue;
    d.max_abs_diff = std::max(d.max_abs_diff, (a[i] - b[i]).abs().max().item<double>());
    d.max_abs_reference = std::max(d.max_abs_reference, b[i].abs().max().item<double>());
  }
  return d;
}

/// The first line of an exception's message, without '|' (it goes into a markdown cell).
std::string short_message(const std::exception& e) {
  const auto* c10_error = dynamic_cast<const c10::Error*>(&e);
  std::string text = c10_error != nullptr ? c10_error->what_without_backtrace() : e.what();
  text = text.substr(0, text.find('\n'));
  std::replace(text.begin(), text.end(), '|', '/');
  return text.size() > 160 ? text.substr(0, 157) + "..." : text;
}

/// While alive, notes the innermost LibTorch op (aten op or autograd node, by RecordFunction
/// callbacks on this thread) that an exception unwound, so that a caught exception can name the
/// op that threw. Costs two callbacks per op: not for timed code.
class ThrowingOpRecorder {
 public:
  ThrowingOpRecorder()
      : handle_(at::addThreadLocalCallback(at::RecordFunctionCallback(&on_start, &on_end))) {
    state() = State{};
  }
  ~ThrowingOpRecorder() { at::removeCallback(handle_); }
  ThrowingOpRecorder(const ThrowingOpRecorder&) = delete;
  ThrowingOpRecorder& operator=(const ThrowingOpRecorder&) = delete;

  /// The op's name, e.g. "aten::native_batch_norm"; empty while no exception unwound an op.
  /// Readable after the recorder ends (the catch block), until the next one starts.
  static const std::string& op() { return state().thrown; }

 private:
  struct State {
    std::vector<std::string> open;  // ops started and not yet ended, outermost first
    std::string thrown;
  };
  static State& state() {
    thread_local State s;
    return s;
  }
  static std::unique_ptr<at::ObserverContext> on_start(const at::RecordFunction& fn) {
    state().open.emplace_back(fn.name());
    return nullptr;
  }
  // An op ending while an exception is in flight is being unwound; the first such is innermost.
  static void on_end(const at::RecordFunction&, at::ObserverContext*) {
    State& s = state();
    if (s.open.empty()) return;
    if (std::uncaught_exceptions() > 0 && s.thrown.empty()) s.thrown = s.open.back();
    s.open.pop_back();
  }
  at::CallbackHandle handle_;
};

/// short_message(e) prefixed with the op ThrowingOpRecorder saw thrown, if any.
std::string op_message(const std::exception& e) {
  const std::string& op = ThrowingOpRecorder::op();
  return op.empty() ? short_message(e) : op + ": " + short_message(e);
}

/// One variant's network (the same initial weights and inputs as every other variant), its
/// optimiser, and what the rounds measured. A variant whose training (inference) threw once is
/// not trained (run) again: train_error (infer_error) says why.
struct VariantBench {
  Variant variant{};
  RdpnNet net{nullptr};
  std::unique_ptr<Optimizer> optimizer;
  Synthetic data;         // batch `batch`, 4-D inputs in the variant's layout
  NetInput single;        // batch 1: the first sample of data.input
  NetOutput eval_output;  // eval-mode output on data.input before any training, in fp32
  Deviation maps, pose;   // eval_output against fp32's: decoder maps; rot6d and site
  std::vector<double> train_rate, infer_ms_single, infer_rate;  // one per round
  std::string train_error, infer_error;
};

/// The first sample of `in` as a batch of 1, its 4-D inputs in channels-last when asked.
NetInput first_sample(const NetInput& in, bool channels_last) {
  NetInput one;
  one.rgb = layout(in.rgb.slice(0, 0, 1).contiguous(), channels_last);
  one.xyz_fuse = layout(in.xyz_fuse.slice(0, 0, 1).contiguous(), channels_last);
  one.xyz_out = layout(in.xyz_out.slice(0, 0, 1).contiguous(), channels_last);
  one.uv = layout(in.uv.slice(0, 0, 1).contiguous(), channels_last);
  one.anchors = in.anchors.slice(0, 0, 1).contiguous();
  return one;
}

/// One training step: forward under the variant's autocast, the losses and backward in fp32
/// (on the outputs cast back), the optimiser's update.
void train_step(VariantBench& b) {
  b.optimizer->zero_grad();
  NetOutput out;
  {
    PrecisionGuard autocast(b.variant.precision);
    out = b.net->forward(b.data.input);
  }
  const auto terms = rdpn_losses(output_in_fp32(out), b.data.targets, b.data.objects, {});
  terms.total.backward();
  b.optimizer->step(1e-4);
}

/// Builds variant `v` (seeds 0 for the weights, 1 for the data: the same for all variants),
/// records its eval-mode output on the batch, and warms it up (one training step, one inference
/// pass at batch 1; the first passes allocate and create oneDNN's primitives).
VariantBench make_variant(const Variant& v, const NetOptions& o, int batch) {
  VariantBench b;
  b.variant = v;
  torch::manual_seed(0);
  b.net = RdpnNet(o);
  set_layout(b.net, v.channels_last);
  torch::manual_seed(1);
  b.data = synthetic_batch(o, batch, v.channels_last);
  b.single = first_sample(b.data.input, v.channels_last);
  b.optimizer = std::make_unique<Optimizer>(b.net->parameters(), OptimizerOptions{});
  try {
    ThrowingOpRecorder recorder;
    b.net->eval();
    torch::NoGradGuard no_grad;
    PrecisionGuard autocast(v.precision);
    b.eval_output = output_in_fp32(b.net->forward(b.data.input));
    b.net->forward(b.single);
  } catch (const std::exception& e) {
    b.infer_error = op_message(e);
  }
  b.net->train();
  try {
    ThrowingOpRecorder recorder;
    train_step(b);
  } catch (const std::exception& e) {
    b.train_error = op_message(e);
  }
  return b;
}

/// Seconds that `repeats` calls of `f` take.
double seconds_of(int repeats, const std::function<void()>& f) {
  const auto start = Clock::now();
  for (int i = 0; i < repeats; ++i) f();
  return seconds_since(start);
}

/// One round of variant `b`: `steps` training steps, then in eval mode `steps` inference passes
/// at the batch and steps x batch at batch 1 (the same samples), under one autocast guard (the
/// bf16 weight copies cast once, as an estimator holding the guard would).
void run_round(VariantBench& b, int steps) {
  const int batch = static_cast<int>(b.data.input.rgb.size(0));
  if (b.train_error.empty()) {
    try {
      b.train_rate.push_back(steps * batch / seconds_of(steps, [&] { train_step(b); }));
    } catch (const std::exception& e) {
      b.train_error = short_message(e);
    }
  }
  if (b.infer_error.empty()) {
    b.net->eval();
    try {
      torch::NoGradGuard no_grad;
      PrecisionGuard autocast(b.variant.precision);
      const double single = seconds_of(steps * batch, [&] { b.net->forward(b.single); });
      const double batched = seconds_of(steps, [&] { b.net->forward(b.data.input); });
      b.infer_ms_single.push_back(1e3 * single / (steps * batch));
      b.infer_rate.push_back(steps * batch / batched);
    } catch (const std::exception& e) {
      b.infer_error = short_message(e);
    }
    b.net->train();
  }
}

/// The median of `v`; 0 when empty.
double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

/// `value` through printf format `fmt` (one double conversion, under 64 characters).
std::string format(const char* fmt, double value) {
  char text[64];
  std::snprintf(text, sizeof text, fmt, value);
  return text;
}

/// "a / reference" as "1.23x", or "-" where either is missing.
std::string ratio(double a, double reference) {
  return a > 0 && reference > 0 ? format("%.2fx", a / reference) : "-";
}

/// A table cell of `d`: "diff (of largest |fp32|)", or only the latter for the fp32 row.
std::string deviation_cell(const Deviation& d, bool reference) {
  if (reference) return "(max \\|fp32\\| " + format("%.3g", d.max_abs_reference) + ")";
  return format("%.3g", d.max_abs_diff) + " (of " + format("%.3g", d.max_abs_reference) + ")";
}

/// Sets every variant's maps / pose deviation from fp32 (variants[0]).
void compare_outputs(std::vector<VariantBench>& variants) {
  const NetOutput& ref = variants[0].eval_output;
  for (auto& b : variants) {
    if (!b.eval_output.rot6d.defined() || !ref.rot6d.defined()) continue;
    const NetOutput& out = b.eval_output;
    b.maps = deviation({out.mask_out, out.coordinates, out.region_logit},
                       {ref.mask_out, ref.coordinates, ref.region_logit});
    b.pose = deviation({out.rot6d, out.site}, {ref.rot6d, ref.site});
  }
}

/// The markdown table of the medians over rounds, variants[0] (fp32) the reference of the ratios.
void print_precision_table(const std::vector<VariantBench>& variants, int batch) {
  std::printf(
      "| variant | train samples/s | train vs fp32 | infer ms/crop, batch 1 | infer samples/s, "
      "batch %d | infer vs fp32 (batch 1; batch %d) | max \\|diff\\| decoder maps | max "
      "\\|diff\\| rot6d, site |\n|---|---|---|---|---|---|---|---|\n",
      batch, batch);
  const VariantBench& ref = variants[0];
  const double ref_train = median(ref.train_rate), ref_ms = median(ref.infer_ms_single),
               ref_infer = median(ref.infer_rate);
  for (const auto& b : variants) {
    const double train = median(b.train_rate), ms = median(b.infer_ms_single),
                 infer = median(b.infer_rate);
    const bool is_ref = &b == &ref;
    const std::string train_cell =
        b.train_error.empty() ? format("%.2f", train) : "failed: " + b.train_error;
    const std::string ms_cell =
        b.infer_error.empty() ? format("%.1f", ms) : "failed: " + b.infer_error;
    const std::string rate_cell = b.infer_error.empty() ? format("%.2f", infer) : "-";
    const bool has_output = b.eval_output.rot6d.defined();
    std::printf("| %s | %s | %s | %s | %s | %s; %s | %s | %s |\n", b.variant.name,
                train_cell.c_str(), ratio(train, ref_train).c_str(), ms_cell.c_str(),
                rate_cell.c_str(), ratio(ref_ms, ms).c_str(), ratio(infer, ref_infer).c_str(),
                has_output ? deviation_cell(b.maps, is_ref).c_str() : "-",
                has_output ? deviation_cell(b.pose, is_ref).c_str() : "-");
  }
  std::fflush(stdout);
}

/// The --precision-table mode: every variant of kVariants built, then `rounds` rounds of each in
/// turn (machine load falls on all alike), then the medians over rounds as one markdown table.
/// steps, rounds >= 1.
void precision_table(const std::string& preset, const NetOptions& o, int batch, int steps,
                     int rounds, int threads) {
  RdpnNet probe(o);
  std::printf(
      "preset %s (decoder %d channels, %d conv pairs), %.2f forward GFLOPs/sample, %.1f M "
      "parameters; threads %d, batch %d, %d steps x %d rounds; oneDNN %s\n\n",
      preset.c_str(), o.decoder_channels, o.decoder_conv_pairs, forward_flops(probe) / 1e9,
      parameter_count(probe) / 1e6, threads, batch, steps, rounds,
      at::hasMKLDNN() ? at::get_mkldnn_version().c_str() : "no");
  std::vector<VariantBench> variants;
  for (const auto& v : kVariants) variants.push_back(make_variant(v, o, batch));
  compare_outputs(variants);
  for (int r = 0; r < rounds; ++r)
    for (auto& b : variants) run_round(b, steps);
  print_precision_table(variants, batch);
  std::printf(
      "\nMedians over %d rounds. vs fp32: the fp32 time over the variant's (> 1: faster). Train: "
      "forward under the variant, losses, backward, Ranger step. Infer: eval mode, no grad. max "
      "|diff|: eval-mode outputs at initialisation on the same batch against fp32's (of: the "
      "largest |fp32| output).\n",
      rounds);
}

}  // namespace

int main(int argc, char** argv) {
  rdpn::train::ensure_passive_omp_wait(argv);
  std::string split, presets = "cpu,paper", preset = "cpu";
  int threads = 2, batch = 8, steps = 3, fit_steps = 20, rounds = 3;
  bool table = false;
  DecoderOverride decoder;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i], value = argv[i + 1];
    if (key == "--split")
      split = value;
    else if (key == "--threads")
      threads = std::atoi(value.c_str());
    else if (key == "--batch")
      batch = std::atoi(value.c_str());
    else if (key == "--steps")
      steps = std::atoi(value.c_str());
    else if (key == "--presets")
      presets = value;
    else if (key == "--fit-steps")
      fit_steps = std::atoi(value.c_str());
    else if (key == "--channels-last")
      g_channels_last = value == "1";
    else if (key == "--precision-table")
      table = value == "1";
    else if (key == "--rounds")
      rounds = std::atoi(value.c_str());
    else if (key == "--preset")
      preset = value;
    else if (key == "--decoder-channels")
      decoder.channels = std::atoi(value.c_str());
    else if (key == "--decoder-conv-pairs")
      decoder.conv_pairs = std::atoi(value.c_str());
    else {
      std::fprintf(stderr, "unknown option %s\n", key.c_str());
      return EXIT_FAILURE;
    }
  }
  set_torch_threads(threads, 1);
  if (table) {
    if (steps < 1 || rounds < 1) {
      std::fprintf(stderr, "--steps and --rounds must be at least 1\n");
      return EXIT_FAILURE;
    }
    precision_table(preset, bench_options(preset, decoder), batch, steps, rounds, threads);
    return EXIT_SUCCESS;
  }
  const double conv = bare_conv_gflops(batch, 256, 64);
  std::printf("threads %d, batch %d, oneDNN %s; bare 3x3 conv 256->256 at 64x64: %.1f GFLOP/s\n\n",
              threads, batch, at::hasMKLDNN() ? "yes" : "no", conv);
  std::printf(
      "| preset | forward GFLOPs/sample | train samples/s | train GFLOP/s (of conv) | infer "
      "samples/s | infer GFLOP/s (of conv) |\n|---|---|---|---|---|---|\n");
  std::stringstream list(presets);
  std::string name;
  while (std::getline(list, name, ','))
    bench_preset(name, bench_options(name, decoder), batch, steps, conv);

  if (!split.empty()) {
    // The real training loop (loader threads, augmentation, losses, Ranger) on the cpu preset.
    const auto out = std::filesystem::temp_directory_path() / "rdpn-bench-train-fit";
    std::filesystem::remove_all(out);
    std::ostringstream yaml;
    yaml << "data: {splits: [" << split << "]}\nmodel: {preset: cpu}\n"
         << "train: {steps: " << fit_steps << ", batch_size: " << batch << ", threads: " << threads
         << ", loader_threads: 2, prefetch: 4, log_every: 5, checkpoint_every: 100000, out: "
         << out.string() << "}\n";
    const TrainConfig config = parse_config(yaml.str(), "bench");
    FitOptions options;
    options.progress = false;
    const FitResult result = fit(config, options);
    std::printf(
        "\nfit (cpu preset, real data from %s, %d steps, loader threads 2): %.2f samples/s, "
        "%.1f %% of the step time waiting for data\n",
        split.c_str(), fit_steps, result.samples_per_second, 100 * result.data_wait_share);
    std::filesystem::remove_all(out);
  }
  return EXIT_SUCCESS;
}
