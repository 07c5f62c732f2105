// The files `twinrig calibrate camera` writes.
#include <nlohmann/json.hpp>

#include "calibration/camera_calibration.hpp"
#include "core/schema.hpp"
#include "output/plot.hpp"
#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/perception/image_io.hpp"

namespace twinrig::scenarios {

namespace {

nlohmann::json measurement_json(const StillRecordingNoise& r) {
  nlohmann::json j;
  j["frames"] = r.frames;
  j["width"] = r.width, j["height"] = r.height;
  j["still_pixel_fraction"] = r.static_fraction;
  j["exposure_drift"] = r.exposure_drift;
  j["output_range"] = r.output_range;
  static const char* kChannels[] = {"red", "green", "blue"};
  for (int c = 0; c < 3; ++c)
    for (const auto& b : r.colour[c])
      j["colour"][kChannels[c]].push_back({{"levels", {b.lo, b.hi}}, {"pixels", b.pixels}, {"sd_levels", b.sd}});
  for (const auto& b : r.correlation)
    if (b.pixels > 0)
      j["channel_correlation"].push_back({{"green_levels", {b.lo, b.hi}}, {"pixels", b.pixels}, {"red_green", b.red_green},
                                          {"red_blue", b.red_blue}, {"green_blue", b.green_blue}});
  if (r.has_depth) {
    for (const auto& d : r.depth) {
      if (d.hole_pixels == 0) continue;
      j["depth"].push_back({{"metres", {d.lo_m, d.hi_m}},
                            {"pixels", d.pixels},
                            {"sd_mm", 1000.0 * d.sd_m},
                            {"step_pixels", d.step_pixels},
                            {"step_mm", 1000.0 * d.step_m},
                            {"hole_pixels", d.hole_pixels},
                            {"hole_fraction", d.hole_fraction}});
    }
    j["never_valid_fraction"] = r.never_valid_fraction;
  }
  return j;
}

Series curve(const std::string& name, unsigned colour) { return Series{name, {}, {}, colour}; }

}  // namespace

void write_camera_calibration(const CameraCalibration& cal, const std::filesystem::path& out, const std::string& source) {
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw std::runtime_error(out.string() + ": cannot create the output folder: " + ec.message());

  std::ostringstream comment;
  comment << "Camera preset fitted by `twinrig calibrate camera` from " << source << " (" << cal.recording.frames << " frames, "
          << 100.0 * cal.recording.static_fraction << " % still pixels).\n"
          << "Name it in a scenario: camera: {..., preset: <this file>}. Fitted values and their sd: report.json.";
  perception::atomic_write_file(out / "preset.yaml", camera_preset_yaml(cal.photometric, cal.sensor, comment.str()));

  nlohmann::json j;
  j["source"] = source;
  j["seconds"] = cal.seconds;
  for (const auto& v : cal.values)
    j["fitted"].push_back({{"key", v.key}, {"value", v.value}, {"sd", v.sd}, {"identifiable", v.identifiable}, {"note", v.note}});
  j["not_fitted"] = cal.not_fitted;
  j["colour_worst_bin"] = cal.colour_worst_bin;
  if (cal.recording.has_depth) j["depth_worst_bin"] = cal.depth_worst_bin;
  j["recording"] = measurement_json(cal.recording);
  j["twin"] = measurement_json(cal.twin);
  perception::atomic_write_file(out / "report.json", j.dump(2) + "\n");

  // The pixels measured: the recording's mean colour where still, dimmed and reddened where not.
  perception::ColourImage still = cal.recording.mean_colour;
  for (std::size_t i = 0; i < cal.recording.static_mask.size(); ++i)
    if (!cal.recording.static_mask[i]) {
      std::uint8_t* x = &still.data[3 * i];
      x[0] = static_cast<std::uint8_t>(96 + x[0] / 4), x[1] = static_cast<std::uint8_t>(x[1] / 4), x[2] = static_cast<std::uint8_t>(x[2] / 4);
    }
  perception::write_colour_png(out / "still_pixels.png", still);

  // The curves: the recording's beside the twin's (the same measurement on the twin's frames of the scene).
  static const char* kChannels[] = {"red", "green", "blue"};
  std::vector<Panel> colour;
  for (int c = 0; c < 3; ++c) {
    Panel p{std::string("temporal noise, ") + kChannels[c] + " channel", "mean level (8-bit)", "sd (levels)", {}};
    Series real = curve("recording", 0x1f77b4), twin = curve("twin, fitted preset", 0xd62728);
    for (std::size_t b = 0; b < cal.recording.colour[c].size(); ++b) {
      const auto& r = cal.recording.colour[c][b];
      const auto& t = cal.twin.colour[c][b];
      const double x = 0.5 * (r.lo + r.hi);
      if (r.pixels >= 50) real.x.push_back(x), real.y.push_back(r.sd);
      if (t.pixels >= 50) twin.x.push_back(x), twin.y.push_back(t.sd);
    }
    p.series = {real, twin};
    colour.push_back(p);
  }
  write_plot(out / "noise_colour.png", colour);
  if (!cal.recording.has_depth) return;
  Panel sd{"depth temporal noise", "depth (m)", "sd (mm)", {}}, step{"depth quantisation step", "depth (m)", "step (mm)", {}},
      holes{"holes: frames without a reading, of still pixels that have one", "depth (m)", "fraction", {}};
  Series sd_r = curve("recording", 0x1f77b4), sd_t = curve("twin, fitted preset", 0xd62728);
  Series st_r = sd_r, st_t = sd_t, ho_r = sd_r, ho_t = sd_t;
  for (std::size_t b = 0; b < cal.recording.depth.size(); ++b) {
    const auto& r = cal.recording.depth[b];
    const auto& t = cal.twin.depth[b];
    const double x = 0.5 * (r.lo_m + r.hi_m);
    if (r.pixels >= 50) sd_r.x.push_back(x), sd_r.y.push_back(1000 * r.sd_m);
    if (t.pixels >= 50) sd_t.x.push_back(x), sd_t.y.push_back(1000 * t.sd_m);
    if (r.step_pixels >= 50) st_r.x.push_back(x), st_r.y.push_back(1000 * r.step_m);
    if (t.step_pixels >= 50) st_t.x.push_back(x), st_t.y.push_back(1000 * t.step_m);
    if (r.hole_pixels >= 50) ho_r.x.push_back(x), ho_r.y.push_back(r.hole_fraction);
    if (t.hole_pixels >= 50) ho_t.x.push_back(x), ho_t.y.push_back(t.hole_fraction);
  }
  sd.series = {sd_r, sd_t}, step.series = {st_r, st_t}, holes.series = {ho_r, ho_t};
  write_plot(out / "noise_depth.png", {sd, step, holes});
}

}  // namespace twinrig::scenarios
