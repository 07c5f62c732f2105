#include "core/schema.hpp"

#include <algorithm>
#include <cctype>

namespace twinrig::scenarios {

bool is_identifier(const std::string& s, std::string_view extra) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [&](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || extra.find(c) != std::string_view::npos;
  });
}

bool path_exists(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::exists(p, ec);
}
bool folder_exists(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_directory(p, ec);
}

void read_manipulator_rig(Section& t, const std::filesystem::path& file, double timestep_s, ManipulatorRig& rig) {
  const std::string urdf = t.text("urdf", std::nullopt);
  rig.urdf = resolve_against(file, urdf);
  if (!path_exists(rig.urdf)) t.fail_key("urdf", "URDF file '" + rig.urdf.string() + "' does not exist");
  rig.control_rate_hz = t.number("control_rate", rig.control_rate_hz, 0.0, 100000.0, true);
  if (rig.control_rate_hz * timestep_s > 1.0 + 1e-9)
    t.fail_key("control_rate", "control rate exceeds the physics rate (1 / physics.timestep)");
  rig.pressure_noise_pa = t.number("pressure_noise", rig.pressure_noise_pa, 0.0, 1e5);
  rig.command_delay_s = t.number("command_delay", rig.command_delay_s, 0.0, 0.1);
  Section g = t.section("gains");
  control::PneumaticServoGains& k = rig.gains;
  k.kp = g.number("kp", k.kp, 0.0, 1e6);
  k.ki = g.number("ki", k.ki, 0.0, 1e8);
  k.kv = g.number("kv", k.kv, 0.0, 1e5);
  k.kvff = g.number("kvff", k.kvff, 0.0, 1e5);
  k.kaff = g.number("kaff", k.kaff, 0.0, 1e4);
  k.kf = g.number("kf", k.kf, 0.0, 10.0);
  k.dead_zone_comp = g.number("dead_zone_comp", k.dead_zone_comp, 0.0, 5.0);
  k.integral_limit = g.number("integral_limit", k.integral_limit, 0.0, 1.0);
  k.velocity_filter_hz = g.number("velocity_filter_hz", k.velocity_filter_hz, 0.0, 1e4, true);
  k.pressure_highpass_hz = g.number("pressure_highpass_hz", k.pressure_highpass_hz, 0.0, 1e3, true);
  g.finish();
  Section p = t.section("pneumatics");
  sim::PneumaticCylinderParams& c = rig.cylinder;
  c.supply_pressure = p.number("supply_pressure", c.supply_pressure, 1.5e5, 1.2e6);
  c.coulomb_friction = p.number("coulomb_friction", c.coulomb_friction, 0.0, 500.0);
  c.static_friction = p.number("static_friction", c.static_friction, 0.0, 500.0);
  if (c.static_friction < c.coulomb_friction) p.fail_key("static_friction", "must not be below coulomb_friction");
  c.spool_time_constant = p.number("spool_time_constant", c.spool_time_constant, 0.0, 1.0, true);
  c.dead_volume_1 = c.dead_volume_2 = p.number("dead_volume", c.dead_volume_1, 0.0, 1e-3, true);
  p.finish();
}

sim::StructuredLightConfig read_sensor(Section& s, sim::StructuredLightConfig c) {
  c.baseline_m = s.number("baseline", c.baseline_m, -1.0, 1.0);
  c.quantise_disparity = s.boolean("quantise_disparity", c.quantise_disparity);
  c.disparity_step_px = s.number("disparity_step", c.disparity_step_px, 0.0, 10.0, true);
  c.ir_focal_px = s.number("ir_focal", c.ir_focal_px, 0.0, 5000.0);
  c.axial_noise = s.boolean("axial_noise", c.axial_noise);
  c.axial_sigma_m = s.number("axial_sigma", c.axial_sigma_m, 0.0, 0.5);
  c.axial_quadratic_per_m = s.number("axial_quadratic", c.axial_quadratic_per_m, 0.0, 1.0);
  c.axial_vertex_m = s.number("axial_vertex", c.axial_vertex_m, 0.0, 10.0);
  c.axial_incidence_m = s.number("axial_incidence", c.axial_incidence_m, 0.0, 0.1);
  c.lateral_noise = s.boolean("lateral_noise", c.lateral_noise);
  c.lateral_sigma_px = s.number("lateral_sigma", c.lateral_sigma_px, 0.0, 20.0);
  c.lateral_incidence_px = s.number("lateral_incidence", c.lateral_incidence_px, 0.0, 5.0);
  c.flicker_fraction = s.number("flicker_fraction", c.flicker_fraction, 0.0, 1.0);
  c.flicker_quadratic_per_m2 = s.number("flicker_quadratic", c.flicker_quadratic_per_m2, 0.0, 1.0);
  c.flicker_dropout = s.number("flicker_dropout", c.flicker_dropout, 0.0, 1.0);
  c.grazing_holes = s.boolean("grazing_holes", c.grazing_holes);
  c.max_incidence_deg = s.number("max_incidence_deg", c.max_incidence_deg, 0.0, 90.0, true);
  c.shadows = s.boolean("shadows", c.shadows);
  c.range_limits = s.boolean("range_limits", c.range_limits);
  c.min_range_m = s.number("min_range", c.min_range_m, 0.0, 100.0);
  c.max_range_m = s.number("max_range", c.max_range_m, 0.0, 100.0, true);
  if (c.min_range_m >= c.max_range_m) s.fail_key("max_range", "must be greater than min_range");
  return c;
}

sim::PhotometricConfig read_photometric(Section& p, bool still_scenes, const sim::PhotometricConfig* base) {
  sim::PhotometricConfig c = base ? *base : sim::PhotometricConfig{};
  if (p.has("preset")) c = read_camera_preset(p, "preset").photometric;
  c.enabled = p.boolean("enabled", true);
  c.blur = p.boolean("blur", c.blur);
  c.blur_sigma_px = p.number("blur_sigma", c.blur_sigma_px, 0.0, 20.0);
  c.vignetting = p.boolean("vignetting", c.vignetting);
  c.vignetting_strength = p.number("vignetting_strength", c.vignetting_strength, 0.0, 1.0);
  c.exposure = p.number("exposure", c.exposure, 0.0, 100.0, true);
  c.analog_gain = p.number("analog_gain", c.analog_gain, 1.0, 64.0);
  c.auto_exposure = p.boolean("auto_exposure", c.auto_exposure);
  c.ae_target = p.number("ae_target", c.ae_target, 0.0, 0.99, true);
  c.ae_speed = p.number("ae_speed", c.ae_speed, 0.0, 1.0, true);
  c.exposure_min = p.number("exposure_min", c.exposure_min, 0.0, 100.0, true);
  c.exposure_max = p.number("exposure_max", c.exposure_max, 0.0, 100.0, true);
  if (c.exposure_max < c.exposure_min) p.fail_key("exposure_max", "must not be below exposure_min");
  c.noise = p.boolean("noise", c.noise);
  c.full_well_e = p.number("full_well", c.full_well_e, 1.0, 1e7);
  c.read_noise_e = p.number("read_noise", c.read_noise_e, 0.0, 1e4);
  c.quantise_raw = p.boolean("quantise_raw", c.quantise_raw);
  c.adc_bits = static_cast<int>(p.integer("adc_bits", c.adc_bits, 8, 16));
  c.white_balance = p.boolean("white_balance", c.white_balance);
  const std::array<double, 3> wb = p.point("white_balance_gains", c.white_balance_gains, 8.0);
  for (std::size_t i = 0; i < 3; ++i)
    if (!(wb[i] > 0)) p.fail_key("white_balance_gains", "element " + std::to_string(i) + " must be > 0");
  c.white_balance_gains = wb;
  const std::array<double, 3> response = p.point("channel_response", c.channel_response, 4.0);
  for (std::size_t i = 0; i < 3; ++i)
    if (!(response[i] > 0)) p.fail_key("channel_response", "element " + std::to_string(i) + " must be > 0");
  c.channel_response = response;
  c.bayer = p.boolean("bayer", c.bayer);
  static const char* kPatterns[] = {"rggb", "bggr", "grbg", "gbrg"};
  const std::string pattern = p.choice("pattern", kPatterns[static_cast<int>(c.pattern)], {"rggb", "bggr", "grbg", "gbrg"});
  for (int i = 0; i < 4; ++i)
    if (pattern == kPatterns[i]) c.pattern = static_cast<sim::BayerPattern>(i);
  c.demosaic = p.choice("demosaic", c.demosaic == sim::DemosaicMethod::kBilinear ? "bilinear" : "edge_aware",
                        {"bilinear", "edge_aware"}) == "bilinear"
                   ? sim::DemosaicMethod::kBilinear
                   : sim::DemosaicMethod::kEdgeAware;
  c.tone_curve = p.boolean("tone_curve", c.tone_curve);
  c.tone_contrast = p.number("tone_contrast", c.tone_contrast, -1.0, 1.0);
  c.tone_knee = p.number("tone_knee", c.tone_knee, 0.0, 1.0, true);
  c.tone_knee_slope = p.number("tone_knee_slope", c.tone_knee_slope, 0.0, 1.0, true);
  c.output_min = static_cast<int>(p.integer("output_min", c.output_min, 0, 254));
  c.output_max = static_cast<int>(p.integer("output_max", c.output_max, 1, 255));
  if (c.output_max <= c.output_min) p.fail_key("output_max", "must be above output_min");
  c.jpeg = p.boolean("jpeg", c.jpeg);
  c.jpeg_quality = static_cast<int>(p.integer("jpeg_quality", c.jpeg_quality, 1, 100));
  c.motion_blur = p.boolean("motion_blur", c.motion_blur);
  if (c.motion_blur && still_scenes) p.fail_key("motion_blur", "this camera's renders are still scenes (one state each): nothing moves during the exposure");
  c.exposure_time_s = p.number("exposure_time", c.exposure_time_s, 0.0, 1.0, true);
  c.motion_blur_samples = static_cast<int>(p.integer("motion_blur_samples", c.motion_blur_samples, 2, 32));
  p.finish();
  return c;
}

CameraPreset read_camera_preset_file(const std::filesystem::path& file) {
  const std::string f = file.string();
  if (!path_exists(file)) throw ScenarioError(f + ": no such camera preset file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(f);
  } catch (const YAML::BadFile&) {
    throw ScenarioError(f + ": cannot read the camera preset file");
  } catch (const YAML::Exception& e) {
    throw ScenarioError(f + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
  if (!root || root.IsNull()) throw ScenarioError(f + ": the camera preset file is empty");
  reject_duplicate_keys(root, f);
  Section top(f, root, "");
  CameraPreset preset;
  if (!top.has("photometric") && !top.has("sensor")) top.fail_at(root.Mark().line, "a camera preset needs a photometric or a sensor mapping");
  if (top.has("photometric")) {
    Section p = top.section("photometric");
    if (p.has("preset")) p.fail_key("preset", "a preset file names no other preset");
    preset.photometric = read_photometric(p);
  }
  if (top.has("sensor")) {
    Section s = top.section("sensor");
    preset.sensor = read_sensor(s, {});
    s.finish();
  }
  top.finish();
  return preset;
}

CameraPreset read_camera_preset(Section& at, const std::string& key) {
  const std::string name = at.text(key, std::nullopt);
  if (name.size() > 5 && name.ends_with(".yaml")) {
    try {
      return read_camera_preset_file(resolve_against(at.file(), name));
    } catch (const ScenarioError& e) {
      at.fail_key(key, e.what());
    }
  }
  const auto& names = sim::photometric_preset_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    at.fail_key(key, "unknown camera preset '" + name + "': expected one of " + list + ", or a camera preset file (.yaml)");
  }
  return {sim::photometric_preset(name), std::nullopt};
}

namespace {
std::string yaml_number(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}
std::string yaml_triple(const std::array<double, 3>& v) {
  return "[" + yaml_number(v[0]) + ", " + yaml_number(v[1]) + ", " + yaml_number(v[2]) + "]";
}
const char* yaml_bool(bool b) { return b ? "true" : "false"; }
}  // namespace

std::string camera_preset_yaml(const sim::PhotometricConfig& c, const sim::StructuredLightConfig& s, const std::string& comment) {
  static const char* kPatterns[] = {"rggb", "bggr", "grbg", "gbrg"};
  std::ostringstream o;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) o << "# " << line << "\n";
  o << "photometric:\n";
  const auto key = [&o](const char* k, const std::string& v) { o << "  " << k << ": " << v << "\n"; };
  key("enabled", yaml_bool(c.enabled));
  key("blur", yaml_bool(c.blur));
  key("blur_sigma", yaml_number(c.blur_sigma_px));
  key("vignetting", yaml_bool(c.vignetting));
  key("vignetting_strength", yaml_number(c.vignetting_strength));
  key("exposure", yaml_number(c.exposure));
  key("analog_gain", yaml_number(c.analog_gain));
  key("auto_exposure", yaml_bool(c.auto_exposure));
  key("ae_target", yaml_number(c.ae_target));
  key("ae_speed", yaml_number(c.ae_speed));
  key("exposure_min", yaml_number(c.exposure_min));
  key("exposure_max", yaml_number(c.exposure_max));
  key("noise", yaml_bool(c.noise));
  key("full_well", yaml_number(c.full_well_e));
  key("read_noise", yaml_number(c.read_noise_e));
  key("quantise_raw", yaml_bool(c.quantise_raw));
  key("adc_bits", std::to_string(c.adc_bits));
  key("channel_response", yaml_triple(c.channel_response));
  key("white_balance", yaml_bool(c.white_balance));
  key("white_balance_gains", yaml_triple(c.white_balance_gains));
  key("bayer", yaml_bool(c.bayer));
  key("pattern", kPatterns[static_cast<int>(c.pattern)]);
  key("demosaic", c.demosaic == sim::DemosaicMethod::kBilinear ? "bilinear" : "edge_aware");
  key("tone_curve", yaml_bool(c.tone_curve));
  key("tone_contrast", yaml_number(c.tone_contrast));
  key("tone_knee", yaml_number(c.tone_knee));
  key("tone_knee_slope", yaml_number(c.tone_knee_slope));
  key("output_min", std::to_string(c.output_min));
  key("output_max", std::to_string(c.output_max));
  key("jpeg", yaml_bool(c.jpeg));
  key("jpeg_quality", std::to_string(c.jpeg_quality));
  key("motion_blur", yaml_bool(c.motion_blur));
  key("exposure_time", yaml_number(c.exposure_time_s));
  key("motion_blur_samples", std::to_string(c.motion_blur_samples));
  o << "sensor:\n";
  key("baseline", yaml_number(s.baseline_m));
  key("quantise_disparity", yaml_bool(s.quantise_disparity));
  key("disparity_step", yaml_number(s.disparity_step_px));
  key("ir_focal", yaml_number(s.ir_focal_px));
  key("axial_noise", yaml_bool(s.axial_noise));
  key("axial_sigma", yaml_number(s.axial_sigma_m));
  key("axial_quadratic", yaml_number(s.axial_quadratic_per_m));
  key("axial_vertex", yaml_number(s.axial_vertex_m));
  key("axial_incidence", yaml_number(s.axial_incidence_m));
  key("lateral_noise", yaml_bool(s.lateral_noise));
  key("lateral_sigma", yaml_number(s.lateral_sigma_px));
  key("lateral_incidence", yaml_number(s.lateral_incidence_px));
  key("flicker_fraction", yaml_number(s.flicker_fraction));
  key("flicker_quadratic", yaml_number(s.flicker_quadratic_per_m2));
  key("flicker_dropout", yaml_number(s.flicker_dropout));
  key("grazing_holes", yaml_bool(s.grazing_holes));
  key("max_incidence_deg", yaml_number(s.max_incidence_deg));
  key("shadows", yaml_bool(s.shadows));
  key("range_limits", yaml_bool(s.range_limits));
  key("min_range", yaml_number(s.min_range_m));
  key("max_range", yaml_number(s.max_range_m));
  return o.str();
}

std::filesystem::path resolve_against(const std::filesystem::path& file, const std::string& text) {
  const std::filesystem::path p(text);
  return p.is_absolute() ? p : file.parent_path() / p;
}

void read_card_recognition(Section& r, perception::CardDatabaseParams& database, perception::CardRecognitionParams& k) {
  database.face_width_px = static_cast<int>(r.integer("face_width", database.face_width_px, 32, 2000));
  if (r.has("extra_face_widths")) {
    database.extra_face_widths_px.clear();
    for (const std::string& w : r.strings("extra_face_widths")) {
      std::size_t used = 0;
      int v = 0;
      try {
        v = std::stoi(w, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != w.size() || v < 32 || v > 2000) r.fail_key("extra_face_widths", "'" + w + "' is not a width in px within [32, 2000]");
      database.extra_face_widths_px.push_back(v);
    }
  }
  if (r.has("grey"))
    database.grey = r.choice("grey", std::nullopt, {"luma", "darkest_channel"}) == "luma" ? perception::CardGrey::kLuma
                                                                                              : perception::CardGrey::kDarkestChannel;
  k.surf.hessian_threshold = r.number("hessian_threshold", k.surf.hessian_threshold, 0.0, 1e6, true);
  k.surf.octaves = static_cast<int>(r.integer("octaves", k.surf.octaves, 1, 6));
  k.max_ratio = r.number("max_ratio", k.max_ratio, 0.0, 1.0, true);
  k.ransac.threshold_px = r.number("ransac_threshold", k.ransac.threshold_px, 0.0, 50.0, true);
  k.min_inliers = static_cast<int>(r.integer("min_inliers", k.min_inliers, 4, 10000));
  k.min_inlier_ratio = r.number("min_inlier_ratio", k.min_inlier_ratio, 0.0, 1.0);
  k.min_distinct_inliers = static_cast<int>(r.integer("min_distinct_inliers", k.min_distinct_inliers, 0, 10000));
  k.shared_points_vote = r.boolean("shared_points_vote", k.shared_points_vote);
  r.finish();
}

}  // namespace twinrig::scenarios
