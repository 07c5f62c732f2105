// `twinrig render`: one frame of a scenario's camera at t = 0: colour.png, depth.png (TUM 16-bit) and
// the ideal depth.
#include <iostream>

#include "cli/command.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/perception/tum_dataset.hpp"
#include "twinrig/scenarios/scenario.hpp"
#include "twinrig/sim/mujoco_world.hpp"
#include "twinrig/sim/simulated_camera.hpp"

namespace twinrig::cli {
namespace {

namespace fs = std::filesystem;

class Render : public Command {
 public:
  CLI::App* add(CLI::App& app) override {
    CLI::App* render = app.add_subcommand("render", "Render the scenario's camera once at t = 0 to PNG files");
    render->add_option("scenario", file_, "scenario YAML file")->required();
    render->add_option("--out", out_, "output folder (default renders/<scenario>/render)");
    return render;
  }

  int run() override {
    const scenarios::Scenario sc = scenarios::load_scenario(file_);
    if (!sc.has_camera) throw std::runtime_error(file_.string() + ": the scenario has no camera section to render");
    const fs::path out = out_.empty() ? fs::path("renders") / sc.name / "render" : out_;
    sim::MujocoWorld world(*sim::cached_model(sc.model), sc.model, sc.timestep_s);  // compiled by the load
    sim::SimulatedRgbdCamera camera(world, sc.camera);
    camera.capture(true);
    auto frame = camera.next();
    if (!frame) {
      std::cerr << "twinrig: the frame was dropped (sensor.frame_drop_probability); nothing rendered\n";
      return 1;
    }
    perception::write_colour_png(out / "colour.png", frame->colour);
    perception::write_depth_png(out / "depth.png", perception::metric_depth(*frame));
    perception::write_depth_png(out / "depth_ideal.png", camera.last_truth().depth);
    std::cout << "wrote " << (out / "colour.png").string() << ", depth.png, depth_ideal.png (16-bit, 1 m = " << perception::kTumDepthScale
              << ")\n";
    return 0;
  }

 private:
  fs::path file_, out_;
};

}  // namespace

std::unique_ptr<Command> render_command() { return std::make_unique<Render>(); }

}  // namespace twinrig::cli
