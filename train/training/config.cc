#include "train/training/config.h"

#include <yaml-cpp/yaml.h>

#include <limits>

#include "render/util/atomic_file.h"
#include "render/util/error.h"
#include "render/util/yaml_reader.h"

namespace rdpn::train {
namespace {

using yaml::Section;

// A copy of `node` without positions: a --set value has no line in the file, and errors about it
// must not name one.
YAML::Node without_marks(const YAML::Node& node) {
  if (node.IsScalar()) return YAML::Node(node.Scalar());
  if (node.IsSequence()) {
    YAML::Node list(YAML::NodeType::Sequence);
    for (const YAML::Node& item : node) list.push_back(without_marks(item));
    return list;
  }
  if (node.IsMap()) {
    YAML::Node map(YAML::NodeType::Map);
    for (const auto& item : node) map[item.first.Scalar()] = without_marks(item.second);
    return map;
  }
  return YAML::Node();
}

// --set section.key=value: the value (YAML syntax) replaces or adds that key in the tree.
void apply_override(YAML::Node& root, const std::string& text, const std::string& where) {
  const size_t equals = text.find('=');
  if (equals == std::string::npos || equals == 0)
    throw_input_error(where, "--set", "section.key=value", text);
  const std::string path = text.substr(0, equals);
  YAML::Node value;
  try {
    value = without_marks(YAML::Load(text.substr(equals + 1)));
  } catch (const YAML::Exception& e) {
    throw_input_error(where, "--set " + path, "a YAML value", e.what());
  }
  YAML::Node node = root;
  size_t start = 0;
  while (true) {
    const size_t dot = path.find('.', start);
    const std::string part = path.substr(start, dot == std::string::npos ? dot : dot - start);
    if (dot == std::string::npos) {
      node[part] = value;
      return;
    }
    YAML::Node child = node[part];
    if (!child) node[part] = YAML::Node(YAML::NodeType::Map);
    YAML::Node next = node[part];
    node.reset(next);
    start = dot + 1;
  }
}

}  // namespace

ObjectTableOptions TrainConfig::object_table_options() const {
  ObjectTableOptions o;
  o.anchors = model.anchors;
  o.recompute_anchors = recompute_anchors;
  o.residual_norm = residual_norm;
  o.pm_points = pm_points;
  o.continuous_steps = continuous_steps;
  return o;
}

SampleOptions TrainConfig::sample_options() const {
  SampleOptions o;
  o.input_size = model.input_size;
  o.k_crop = model.k_crop;
  o.xyz_scale_mm = xyz_scale_mm;
  o.xyz_zoom = xyz_zoom;
  o.zoom = zoom;
  o.augment = augment;
  return o;
}

namespace {

constexpr int kIntMax = std::numeric_limits<int>::max();
constexpr int64_t kInt64Max = std::numeric_limits<int64_t>::max();

// model.site_z's word for the two NetOptions switches.
std::string site_z_name(const NetOptions& m) {
  if (!m.site_z_from_depth) return "regressed";
  return m.site_z_rotated ? "input_depth_rotated" : "input_depth";
}

void read_data(Section s, DataConfig& d) {
  s.get("splits", d.splits);
  s.get("models", d.models);
  s.get("visib_fract_min", d.visib_fract_min, 0, 1);
  s.get("obj_ids", d.obj_ids, 1, 999999);
  s.get_choice("labels", d.labels, {"auto", "files", "render"});
  s.get("cache_frames", d.cache_frames, 1, 100000);
  s.get("max_instances", d.max_instances, 0, kIntMax);
  s.finish();
}

void read_augment(Section s, AugmentOptions& a) {
  s.get("enabled", a.enabled);
  s.get("colour_prob", a.colour_prob, 0, 1);
  s.get("brightness", a.brightness, 0, 1);
  s.get("contrast", a.contrast, 0, 1);
  s.get("saturation", a.saturation, 0, 1);
  s.get("hue", a.hue, 0, 0.5);
  s.get("blur_prob", a.blur_prob, 0, 1);
  s.get("noise_sigma", a.noise_sigma, 0, 255);
  s.get("depth_noise_mm", a.depth_noise_mm, 0, 1e4);
  s.get("depth_dropout", a.depth_dropout, 0, 1);
  s.get("background_prob", a.background_prob, 0, 1);
  s.finish();
}

void read_zoom(Section s, ZoomInOptions& z) {
  s.get("scale_jitter", z.scale_jitter);
  s.get("shift_jitter", z.shift_jitter);
  s.get("pad_scale", z.pad_scale);
  s.finish();
}

void read_model(Section s, TrainConfig& c) {
  const std::string& where = s.context().file;
  s.get("preset", c.preset);
  NetOptions& m = c.model;
  m = NetOptions::preset(c.preset);
  s.get("input_size", m.input_size);
  s.get("backbone_depth", m.backbone_depth);
  s.get("backbone_width", m.backbone_width);
  s.get("anchors", m.anchors);
  s.get("recompute_anchors", c.recompute_anchors);
  s.get_choice("coordinates", "residual", "plain", m.residual);
  s.get_choice("intrinsics", "crop", "org", m.k_crop);
  std::string correspondences = to_string(m.correspondences);
  s.get("correspondences", correspondences);
  m.correspondences = parse_correspondences(correspondences, where + ": model.correspondences");
  s.get("mask_attention", m.mask_attention);
  s.get("region_attention", m.region_attention);
  s.get("fuse_rgb_channels", m.fuse_rgb_channels);
  s.get("fuse_channels", m.fuse_channels);
  s.get("decoder_channels", m.decoder_channels);
  s.get("decoder_conv_pairs", m.decoder_conv_pairs);
  s.get("pose_channels", m.pose_channels);
  s.get("pose_groups", m.pose_groups);
  s.get("pose_fc", m.pose_fc);
  s.get_choice("head_activation", "relu", "leaky_relu", m.head_relu);
  s.get_choice("head_init", "normal", "default", m.head_normal_init);
  s.get_choice("mask_output", "raw", "sigmoid", m.mask_raw);
  std::string site_z = site_z_name(m);
  s.get_choice("site_z", site_z, {"regressed", "input_depth", "input_depth_rotated"});
  m.site_z_from_depth = site_z != "regressed";
  m.site_z_rotated = site_z == "input_depth_rotated";
  s.get_choice("xyz_input", "zoom", "absolute", c.xyz_zoom);
  std::string residual_norm = to_string(c.residual_norm);
  s.get("residual_norm", residual_norm);
  c.residual_norm = parse_residual_norm(residual_norm, where + ": model.residual_norm");
  s.get("xyz_scale_mm", c.xyz_scale_mm, 1e-6, 1e9);
  s.finish();
  m.validate(where);
  if (m.site_z_from_depth && !(c.xyz_zoom && c.xyz_scale_mm == 1000.0))
    throw_input_error(where, "model.site_z",
                      "regressed, or input_depth(_rotated) with model.xyz_input: zoom and "
                      "xyz_scale_mm: 1000 (the camera xyz map's z in SITE's z units)",
                      site_z + " with xyz_input " + std::string(c.xyz_zoom ? "zoom" : "absolute") +
                          " and xyz_scale_mm " + yaml::format_number(c.xyz_scale_mm));
}

void read_loss(Section s, TrainConfig& c) {
  LossWeights& w = c.loss;
  for (auto [key, weight] : {std::pair{"mask", &w.mask},
                             {"region", &w.region},
                             {"coord", &w.coord},
                             {"rot", &w.rot},
                             {"centroid", &w.centroid},
                             {"z", &w.z}}) {
    s.get(key, *weight, 0, 1e6);
  }
  s.get("pm_points", c.pm_points, 1, 1000000);
  s.get("continuous_steps", c.continuous_steps, 1, 1000000);
  s.get_choice("rot_reduction", "sum_xyz", "mean", c.loss.rot_sum_xyz);
  s.finish();
}

void read_optim(Section s, OptimizerOptions& o, ScheduleOptions& schedule) {
  std::string name = to_string(o.kind);
  s.get("name", name);
  o.kind = parse_optimizer_kind(name, s.context().file + ": optim.name");
  s.get("lr", o.lr, std::numeric_limits<double>::min(), 1e6);
  s.get("beta1", o.beta1, 0, 1);
  s.get("beta2", o.beta2, 0, 1);
  s.get("eps", o.eps, 0, 1);
  s.get("weight_decay", o.weight_decay, 0, 1e6);
  s.get("lookahead_k", o.lookahead_k, 1, kIntMax);
  s.get("lookahead_alpha", o.lookahead_alpha, 0, 1);
  s.get("gradient_centralisation", o.gradient_centralisation);
  s.get("warmup_steps", schedule.warmup_steps, 0, kInt64Max);
  s.get("warmup_factor", schedule.warmup_factor, 0, 1);
  s.get("anneal_point", schedule.anneal_point, 0, 1);
  s.get("min_factor", schedule.min_factor, 0, 1);
  s.finish();
}

void read_head(Section s, HeadPhaseConfig& h) {
  s.get("steps", h.steps, 0, kInt64Max);
  s.get("batch_size", h.batch_size, 1, 4096);
  s.get("lr", h.lr, std::numeric_limits<double>::min(), 1e6);
  s.get("warmup_steps", h.warmup_steps, 0, kInt64Max);
  s.get_choice("poses", "random", "dataset", h.random_rotations);
  s.get("occluders", h.occluders);
  s.get_choice("depth_noise", h.depth_noise, {"structured_light", "time_of_flight", "none"});
  s.get_choice("render", h.render, {"sparse", "crop", "frame"});
  s.get("freeze", h.freeze);
  s.get("exact_weight", h.exact_weight, 0, 1e6);
  s.get("corrupt", h.maps.enabled);
  s.get("coord_noise", h.maps.coord_noise);
  s.get("region_flip", h.maps.region_flip);
  s.get("outliers", h.maps.outliers);
  s.get("mask_holes", h.maps.mask_holes, 0, kIntMax);
  s.get("mask_morph", h.maps.mask_morph);
  s.get("confidence_min", h.maps.confidence_min);
  s.get("confidence_max", h.maps.confidence_max);
  s.get("xyz_noise", h.maps.xyz_noise);
  s.finish();
  if (h.maps.confidence_max < h.maps.confidence_min) {
    yaml::fail(s.context(), "head.confidence_max", s.node()["confidence_max"],
               ">= head.confidence_min (" + yaml::format_number(h.maps.confidence_min) + ")");
  }
}

void read_run(Section s, RunConfig& r, int64_t head_steps) {
  s.get("steps", r.steps, 0, kInt64Max);
  s.get("batch_size", r.batch_size, 1, 4096);
  s.get("micro_batches", r.micro_batches, 1, 4096);
  s.get("seed", r.seed);
  s.get("threads", r.threads, 1, 4096);
  s.get("interop_threads", r.interop_threads, 1, 4096);
  s.get("loader_threads", r.loader_threads, 0, 4096);
  s.get("prefetch", r.prefetch, 1, 4096);
  s.get("checkpoint_every", r.checkpoint_every, 1, kInt64Max);
  s.get("keep_every", r.keep_every, 0, kInt64Max);
  s.get("log_every", r.log_every, 1, kInt64Max);
  s.get("out", r.out);
  s.get_choice("device", r.device, {"cpu", "cuda"});
  s.get_choice("precision", r.precision, {"fp32", "bf16"});
  s.finish();
  if (r.precision == "bf16" && r.device != "cpu") {
    yaml::fail(s.context(), "train.precision", s.node()["precision"],
               "fp32 with train.device " + r.device + " (bf16 is CPU autocast)");
  }
  if (r.steps + head_steps < 1) {
    yaml::fail(s.context(), "train.steps", s.node()["steps"], ">= 1 (or head.steps >= 1)");
  }
}

}  // namespace

TrainConfig parse_config(const std::string& yaml_text, const std::string& where,
                         const std::vector<std::string>& overrides) {
  const yaml::Context ctx{where, {}};
  YAML::Node root = yaml::parse(ctx, yaml_text);
  if (!root || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  for (const auto& text : overrides) apply_override(root, text, where);
  if (!root.IsMap()) yaml::fail(ctx, "", root, "a mapping of sections");
  yaml::check_map(ctx, "", root,
                  {"data", "augment", "zoom", "model", "loss", "optim", "head", "train"});
  const YAML::Node& sections = root;
  TrainConfig c;
  read_data(Section(ctx, sections["data"], "data"), c.data);
  read_augment(Section(ctx, sections["augment"], "augment"), c.augment);
  read_zoom(Section(ctx, sections["zoom"], "zoom"), c.zoom);
  read_model(Section(ctx, sections["model"], "model"), c);
  read_loss(Section(ctx, sections["loss"], "loss"), c);
  read_optim(Section(ctx, sections["optim"], "optim"), c.optim, c.schedule);
  read_head(Section(ctx, sections["head"], "head"), c.head);
  read_run(Section(ctx, sections["train"], "train"), c.run, c.head.steps);
  return c;
}

TrainConfig load_config(const std::filesystem::path& file,
                        const std::vector<std::string>& overrides) {
  return parse_config(read_file(file), file.string(), overrides);
}

std::string config_to_yaml(const TrainConfig& c) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "data" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "splits" << YAML::Value << YAML::Flow << c.data.splits;
  e << YAML::Key << "models" << YAML::Value << c.data.models;
  e << YAML::Key << "visib_fract_min" << YAML::Value << c.data.visib_fract_min;
  e << YAML::Key << "obj_ids" << YAML::Value << YAML::Flow << c.data.obj_ids;
  e << YAML::Key << "labels" << YAML::Value << c.data.labels;
  e << YAML::Key << "cache_frames" << YAML::Value << c.data.cache_frames;
  e << YAML::Key << "max_instances" << YAML::Value << c.data.max_instances;
  e << YAML::EndMap;
  const AugmentOptions& a = c.augment;
  e << YAML::Key << "augment" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "enabled" << YAML::Value << a.enabled;
  e << YAML::Key << "colour_prob" << YAML::Value << a.colour_prob;
  e << YAML::Key << "brightness" << YAML::Value << a.brightness;
  e << YAML::Key << "contrast" << YAML::Value << a.contrast;
  e << YAML::Key << "saturation" << YAML::Value << a.saturation;
  e << YAML::Key << "hue" << YAML::Value << a.hue;
  e << YAML::Key << "blur_prob" << YAML::Value << a.blur_prob;
  e << YAML::Key << "noise_sigma" << YAML::Value << a.noise_sigma;
  e << YAML::Key << "depth_noise_mm" << YAML::Value << a.depth_noise_mm;
  e << YAML::Key << "depth_dropout" << YAML::Value << a.depth_dropout;
  e << YAML::Key << "background_prob" << YAML::Value << a.background_prob;
  e << YAML::EndMap;
  e << YAML::Key << "zoom" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "scale_jitter" << YAML::Value << c.zoom.scale_jitter;
  e << YAML::Key << "shift_jitter" << YAML::Value << c.zoom.shift_jitter;
  e << YAML::Key << "pad_scale" << YAML::Value << c.zoom.pad_scale;
  e << YAML::EndMap;
  const NetOptions& m = c.model;
  e << YAML::Key << "model" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "preset" << YAML::Value << c.preset;
  e << YAML::Key << "input_size" << YAML::Value << m.input_size;
  e << YAML::Key << "backbone_depth" << YAML::Value << m.backbone_depth;
  e << YAML::Key << "backbone_width" << YAML::Value << m.backbone_width;
  e << YAML::Key << "anchors" << YAML::Value << m.anchors;
  e << YAML::Key << "recompute_anchors" << YAML::Value << c.recompute_anchors;
  e << YAML::Key << "coordinates" << YAML::Value << (m.residual ? "residual" : "plain");
  e << YAML::Key << "intrinsics" << YAML::Value << (m.k_crop ? "crop" : "org");
  e << YAML::Key << "correspondences" << YAML::Value << to_string(m.correspondences);
  e << YAML::Key << "mask_attention" << YAML::Value << m.mask_attention;
  e << YAML::Key << "region_attention" << YAML::Value << m.region_attention;
  e << YAML::Key << "fuse_rgb_channels" << YAML::Value << m.fuse_rgb_channels;
  e << YAML::Key << "fuse_channels" << YAML::Value << YAML::Flow << m.fuse_channels;
  e << YAML::Key << "decoder_channels" << YAML::Value << m.decoder_channels;
  e << YAML::Key << "decoder_conv_pairs" << YAML::Value << m.decoder_conv_pairs;
  e << YAML::Key << "pose_channels" << YAML::Value << m.pose_channels;
  e << YAML::Key << "pose_groups" << YAML::Value << m.pose_groups;
  e << YAML::Key << "pose_fc" << YAML::Value << YAML::Flow << m.pose_fc;
  e << YAML::Key << "head_activation" << YAML::Value << (m.head_relu ? "relu" : "leaky_relu");
  e << YAML::Key << "head_init" << YAML::Value << (m.head_normal_init ? "normal" : "default");
  e << YAML::Key << "mask_output" << YAML::Value << (m.mask_raw ? "raw" : "sigmoid");
  e << YAML::Key << "site_z" << YAML::Value << site_z_name(m);
  e << YAML::Key << "xyz_input" << YAML::Value << (c.xyz_zoom ? "zoom" : "absolute");
  e << YAML::Key << "residual_norm" << YAML::Value << to_string(c.residual_norm);
  e << YAML::Key << "xyz_scale_mm" << YAML::Value << c.xyz_scale_mm;
  e << YAML::EndMap;
  e << YAML::Key << "loss" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "mask" << YAML::Value << c.loss.mask;
  e << YAML::Key << "region" << YAML::Value << c.loss.region;
  e << YAML::Key << "coord" << YAML::Value << c.loss.coord;
  e << YAML::Key << "rot" << YAML::Value << c.loss.rot;
  e << YAML::Key << "centroid" << YAML::Value << c.loss.centroid;
  e << YAML::Key << "z" << YAML::Value << c.loss.z;
  e << YAML::Key << "pm_points" << YAML::Value << c.pm_points;
  e << YAML::Key << "continuous_steps" << YAML::Value << c.continuous_steps;
  e << YAML::Key << "rot_reduction" << YAML::Value << (c.loss.rot_sum_xyz ? "sum_xyz" : "mean");
  e << YAML::EndMap;
  e << YAML::Key << "optim" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "name" << YAML::Value << to_string(c.optim.kind);
  e << YAML::Key << "lr" << YAML::Value << c.optim.lr;
  e << YAML::Key << "beta1" << YAML::Value << c.optim.beta1;
  e << YAML::Key << "beta2" << YAML::Value << c.optim.beta2;
  e << YAML::Key << "eps" << YAML::Value << c.optim.eps;
  e << YAML::Key << "weight_decay" << YAML::Value << c.optim.weight_decay;
  e << YAML::Key << "lookahead_k" << YAML::Value << c.optim.lookahead_k;
  e << YAML::Key << "lookahead_alpha" << YAML::Value << c.optim.lookahead_alpha;
  e << YAML::Key << "gradient_centralisation" << YAML::Value << c.optim.gradient_centralisation;
  e << YAML::Key << "warmup_steps" << YAML::Value << c.schedule.warmup_steps;
  e << YAML::Key << "warmup_factor" << YAML::Value << c.schedule.warmup_factor;
  e << YAML::Key << "anneal_point" << YAML::Value << c.schedule.anneal_point;
  e << YAML::Key << "min_factor" << YAML::Value << c.schedule.min_factor;
  e << YAML::EndMap;
  const HeadPhaseConfig& h = c.head;
  e << YAML::Key << "head" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "steps" << YAML::Value << h.steps;
  e << YAML::Key << "batch_size" << YAML::Value << h.batch_size;
  e << YAML::Key << "lr" << YAML::Value << h.lr;
  e << YAML::Key << "warmup_steps" << YAML::Value << h.warmup_steps;
  e << YAML::Key << "poses" << YAML::Value << (h.random_rotations ? "random" : "dataset");
  e << YAML::Key << "occluders" << YAML::Value << h.occluders;
  e << YAML::Key << "depth_noise" << YAML::Value << h.depth_noise;
  e << YAML::Key << "render" << YAML::Value << h.render;
  e << YAML::Key << "freeze" << YAML::Value << h.freeze;
  e << YAML::Key << "exact_weight" << YAML::Value << h.exact_weight;
  e << YAML::Key << "corrupt" << YAML::Value << h.maps.enabled;
  e << YAML::Key << "coord_noise" << YAML::Value << h.maps.coord_noise;
  e << YAML::Key << "region_flip" << YAML::Value << h.maps.region_flip;
  e << YAML::Key << "outliers" << YAML::Value << h.maps.outliers;
  e << YAML::Key << "mask_holes" << YAML::Value << h.maps.mask_holes;
  e << YAML::Key << "mask_morph" << YAML::Value << h.maps.mask_morph;
  e << YAML::Key << "confidence_min" << YAML::Value << h.maps.confidence_min;
  e << YAML::Key << "confidence_max" << YAML::Value << h.maps.confidence_max;
  e << YAML::Key << "xyz_noise" << YAML::Value << h.maps.xyz_noise;
  e << YAML::EndMap;
  const RunConfig& r = c.run;
  e << YAML::Key << "train" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "steps" << YAML::Value << r.steps;
  e << YAML::Key << "batch_size" << YAML::Value << r.batch_size;
  e << YAML::Key << "micro_batches" << YAML::Value << r.micro_batches;
  e << YAML::Key << "seed" << YAML::Value << r.seed;
  e << YAML::Key << "threads" << YAML::Value << r.threads;
  e << YAML::Key << "interop_threads" << YAML::Value << r.interop_threads;
  e << YAML::Key << "loader_threads" << YAML::Value << r.loader_threads;
  e << YAML::Key << "prefetch" << YAML::Value << r.prefetch;
  e << YAML::Key << "checkpoint_every" << YAML::Value << r.checkpoint_every;
  e << YAML::Key << "keep_every" << YAML::Value << r.keep_every;
  e << YAML::Key << "log_every" << YAML::Value << r.log_every;
  e << YAML::Key << "out" << YAML::Value << r.out;
  e << YAML::Key << "device" << YAML::Value << r.device;
  e << YAML::Key << "precision" << YAML::Value << r.precision;
  e << YAML::EndMap;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace rdpn::train
