#include "train/training/config.h"

#include <yaml-cpp/yaml.h>

#include <set>

#include "render/util/atomic_file.h"
#include "render/util/error.h"

namespace rdpn::train {
namespace {

// One mapping of the file: typed reads, then finish() rejects keys nobody read.
class Section {
 public:
  Section(const YAML::Node& node, std::string where, std::string prefix)
      : node_(node), where_(std::move(where)), prefix_(std::move(prefix)) {
    if (node_ && !node_.IsMap())
      throw_input_error(where_, prefix_, "a mapping", "another YAML node");
  }

  template <typename T>
  void get(const std::string& key, T& value) {
    used_.insert(key);
    if (!node_ || !node_[key]) return;
    try {
      value = node_[key].as<T>();
    } catch (const YAML::Exception&) {
      throw_input_error(where_, prefix_ + "." + key, type_name<T>(), YAML::Dump(node_[key]));
    }
  }

  const std::string& prefix() const { return prefix_; }

  void finish() const {
    if (!node_) return;
    for (const auto& item : node_) {
      const std::string key = item.first.as<std::string>();
      if (!used_.count(key)) throw_input_error(where_, prefix_ + "." + key, "a known key", key);
    }
  }

 private:
  template <typename T>
  static std::string type_name() {
    if constexpr (std::is_same_v<T, bool>) return "true or false";
    if constexpr (std::is_integral_v<T>) return "an integer";
    if constexpr (std::is_floating_point_v<T>) return "a number";
    if constexpr (std::is_same_v<T, std::string>) return "a string";
    return "a list";
  }
  YAML::Node node_;
  std::string where_, prefix_;
  std::set<std::string> used_;
};

void apply_override(YAML::Node& root, const std::string& text, const std::string& where) {
  const size_t equals = text.find('=');
  if (equals == std::string::npos || equals == 0)
    throw_input_error(where, "--set", "section.key=value", text);
  const std::string path = text.substr(0, equals);
  YAML::Node value;
  try {
    value = YAML::Load(text.substr(equals + 1));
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

template <typename T>
void require(bool ok, const std::string& where, const std::string& key, const std::string& expected,
             const T& found) {
  if (!ok) throw_input_error(where, key, expected, std::to_string(found));
}

}  // namespace

ObjectTableOptions TrainConfig::object_table_options() const {
  ObjectTableOptions o;
  o.anchors = model.anchors;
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

// A two-valued option spelled as one of two words.
void get_choice(Section& section, const std::string& key, const char* yes, const char* no,
                bool& value, const std::string& where) {
  std::string text = value ? yes : no;
  section.get(key, text);
  if (text != yes && text != no)
    throw_input_error(where, section.prefix() + "." + key, std::string(yes) + " or " + no, text);
  value = text == yes;
}

}  // namespace

TrainConfig parse_config(const std::string& yaml_text, const std::string& where,
                         const std::vector<std::string>& overrides) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw_input_error(where, "", "valid YAML", e.what());
  }
  if (!root || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  for (const auto& text : overrides) apply_override(root, text, where);
  if (!root.IsMap()) throw_input_error(where, "", "a mapping of sections", "another YAML node");
  for (const auto& item : root) {
    const std::string key = item.first.as<std::string>();
    static const std::set<std::string> kSections{"data", "augment", "zoom", "model",
                                                 "loss", "optim",   "head", "train"};
    if (!kSections.count(key))
      throw_input_error(where, key, "one of data, augment, zoom, model, loss, optim, head, train",
                        key);
  }
  TrainConfig c;

  Section data(root["data"], where, "data");
  data.get("splits", c.data.splits);
  data.get("models", c.data.models);
  data.get("visib_fract_min", c.data.visib_fract_min);
  data.get("obj_ids", c.data.obj_ids);
  data.get("labels", c.data.labels);
  data.get("cache_frames", c.data.cache_frames);
  data.get("max_instances", c.data.max_instances);
  data.finish();
  if (c.data.labels != "auto" && c.data.labels != "files" && c.data.labels != "render")
    throw_input_error(where, "data.labels", "auto, files or render", c.data.labels);

  Section augment(root["augment"], where, "augment");
  AugmentOptions& a = c.augment;
  augment.get("enabled", a.enabled);
  augment.get("colour_prob", a.colour_prob);
  augment.get("brightness", a.brightness);
  augment.get("contrast", a.contrast);
  augment.get("saturation", a.saturation);
  augment.get("hue", a.hue);
  augment.get("blur_prob", a.blur_prob);
  augment.get("noise_sigma", a.noise_sigma);
  augment.get("depth_noise_mm", a.depth_noise_mm);
  augment.get("depth_dropout", a.depth_dropout);
  augment.get("background_prob", a.background_prob);
  augment.finish();

  Section zoom(root["zoom"], where, "zoom");
  zoom.get("scale_jitter", c.zoom.scale_jitter);
  zoom.get("shift_jitter", c.zoom.shift_jitter);
  zoom.get("pad_scale", c.zoom.pad_scale);
  zoom.finish();

  Section model(root["model"], where, "model");
  model.get("preset", c.preset);
  NetOptions& m = c.model;
  m = NetOptions::preset(c.preset);
  model.get("input_size", m.input_size);
  model.get("backbone_depth", m.backbone_depth);
  model.get("backbone_width", m.backbone_width);
  model.get("anchors", m.anchors);
  get_choice(model, "coordinates", "residual", "plain", m.residual, where);
  get_choice(model, "intrinsics", "crop", "org", m.k_crop, where);
  std::string correspondences = to_string(m.correspondences);
  model.get("correspondences", correspondences);
  m.correspondences = parse_correspondences(correspondences, where + ": model.correspondences");
  model.get("mask_attention", m.mask_attention);
  model.get("region_attention", m.region_attention);
  model.get("fuse_rgb_channels", m.fuse_rgb_channels);
  model.get("fuse_channels", m.fuse_channels);
  model.get("decoder_channels", m.decoder_channels);
  model.get("decoder_conv_pairs", m.decoder_conv_pairs);
  model.get("pose_channels", m.pose_channels);
  model.get("pose_groups", m.pose_groups);
  model.get("pose_fc", m.pose_fc);
  get_choice(model, "head_activation", "relu", "leaky_relu", m.head_relu, where);
  get_choice(model, "head_init", "normal", "default", m.head_normal_init, where);
  get_choice(model, "xyz_input", "zoom", "absolute", c.xyz_zoom, where);
  std::string residual_norm = to_string(c.residual_norm);
  model.get("residual_norm", residual_norm);
  c.residual_norm = parse_residual_norm(residual_norm, where + ": model.residual_norm");
  model.get("xyz_scale_mm", c.xyz_scale_mm);
  model.finish();
  m.validate(where);

  Section loss(root["loss"], where, "loss");
  loss.get("mask", c.loss.mask);
  loss.get("region", c.loss.region);
  loss.get("coord", c.loss.coord);
  loss.get("rot", c.loss.rot);
  loss.get("centroid", c.loss.centroid);
  loss.get("z", c.loss.z);
  loss.get("pm_points", c.pm_points);
  loss.get("continuous_steps", c.continuous_steps);
  get_choice(loss, "rot_reduction", "sum_xyz", "mean", c.loss.rot_sum_xyz, where);
  loss.finish();
  require(c.pm_points >= 1, where, "loss.pm_points", ">= 1", c.pm_points);
  require(c.continuous_steps >= 1, where, "loss.continuous_steps", ">= 1", c.continuous_steps);

  Section optim(root["optim"], where, "optim");
  std::string name = to_string(c.optim.kind);
  optim.get("name", name);
  c.optim.kind = parse_optimizer_kind(name, where + ": optim.name");
  optim.get("lr", c.optim.lr);
  optim.get("beta1", c.optim.beta1);
  optim.get("beta2", c.optim.beta2);
  optim.get("eps", c.optim.eps);
  optim.get("weight_decay", c.optim.weight_decay);
  optim.get("lookahead_k", c.optim.lookahead_k);
  optim.get("lookahead_alpha", c.optim.lookahead_alpha);
  optim.get("gradient_centralisation", c.optim.gradient_centralisation);
  optim.get("warmup_steps", c.schedule.warmup_steps);
  optim.get("warmup_factor", c.schedule.warmup_factor);
  optim.get("anneal_point", c.schedule.anneal_point);
  optim.get("min_factor", c.schedule.min_factor);
  optim.finish();
  require(c.optim.lr > 0, where, "optim.lr", "> 0", c.optim.lr);
  require(c.optim.lookahead_k >= 1, where, "optim.lookahead_k", ">= 1", c.optim.lookahead_k);
  require(c.schedule.warmup_steps >= 0, where, "optim.warmup_steps", ">= 0",
          c.schedule.warmup_steps);

  Section head(root["head"], where, "head");
  HeadPhaseConfig& h = c.head;
  head.get("steps", h.steps);
  head.get("batch_size", h.batch_size);
  head.get("lr", h.lr);
  head.get("warmup_steps", h.warmup_steps);
  get_choice(head, "poses", "random", "dataset", h.random_rotations, where);
  head.get("freeze", h.freeze);
  head.get("corrupt", h.maps.enabled);
  head.get("coord_noise", h.maps.coord_noise);
  head.get("region_flip", h.maps.region_flip);
  head.get("outliers", h.maps.outliers);
  head.get("mask_holes", h.maps.mask_holes);
  head.get("mask_morph", h.maps.mask_morph);
  head.get("confidence_min", h.maps.confidence_min);
  head.get("confidence_max", h.maps.confidence_max);
  head.get("xyz_noise", h.maps.xyz_noise);
  head.finish();
  require(h.steps >= 0, where, "head.steps", ">= 0", h.steps);
  require(h.batch_size >= 1, where, "head.batch_size", ">= 1", h.batch_size);
  require(h.lr > 0, where, "head.lr", "> 0", h.lr);
  require(h.warmup_steps >= 0, where, "head.warmup_steps", ">= 0", h.warmup_steps);
  require(h.maps.mask_holes >= 0, where, "head.mask_holes", ">= 0", h.maps.mask_holes);
  require(h.maps.confidence_max >= h.maps.confidence_min, where, "head.confidence_max",
          ">= head.confidence_min", h.maps.confidence_max);

  Section run(root["train"], where, "train");
  RunConfig& r = c.run;
  run.get("steps", r.steps);
  run.get("batch_size", r.batch_size);
  run.get("seed", r.seed);
  run.get("threads", r.threads);
  run.get("interop_threads", r.interop_threads);
  run.get("loader_threads", r.loader_threads);
  run.get("prefetch", r.prefetch);
  run.get("checkpoint_every", r.checkpoint_every);
  run.get("log_every", r.log_every);
  run.get("out", r.out);
  run.get("device", r.device);
  run.finish();
  require(r.steps >= 0, where, "train.steps", ">= 0", r.steps);
  require(r.steps + c.head.steps >= 1, where, "train.steps", ">= 1 (or head.steps >= 1)", r.steps);
  require(r.batch_size >= 1, where, "train.batch_size", ">= 1", r.batch_size);
  require(r.threads >= 1, where, "train.threads", ">= 1", r.threads);
  require(r.interop_threads >= 1, where, "train.interop_threads", ">= 1", r.interop_threads);
  require(r.loader_threads >= 0, where, "train.loader_threads", ">= 0", r.loader_threads);
  require(r.prefetch >= 1, where, "train.prefetch", ">= 1", r.prefetch);
  require(r.checkpoint_every >= 1, where, "train.checkpoint_every", ">= 1", r.checkpoint_every);
  require(r.log_every >= 1, where, "train.log_every", ">= 1", r.log_every);
  if (r.device != "cpu" && r.device != "cuda")
    throw_input_error(where, "train.device", "cpu or cuda", r.device);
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
  e << YAML::Key << "freeze" << YAML::Value << h.freeze;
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
  e << YAML::Key << "seed" << YAML::Value << r.seed;
  e << YAML::Key << "threads" << YAML::Value << r.threads;
  e << YAML::Key << "interop_threads" << YAML::Value << r.interop_threads;
  e << YAML::Key << "loader_threads" << YAML::Value << r.loader_threads;
  e << YAML::Key << "prefetch" << YAML::Value << r.prefetch;
  e << YAML::Key << "checkpoint_every" << YAML::Value << r.checkpoint_every;
  e << YAML::Key << "log_every" << YAML::Value << r.log_every;
  e << YAML::Key << "out" << YAML::Value << r.out;
  e << YAML::Key << "device" << YAML::Value << r.device;
  e << YAML::EndMap;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace rdpn::train
