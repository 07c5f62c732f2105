#pragma once
// The MuJoCo world: a constant model beside mutable data, stepped with a fixed physics step.
#include <mujoco/mujoco.h>

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

namespace twinrig::sim {

/// A model file that MuJoCo refuses; the message carries the file and MuJoCo's own words.
struct ModelError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The simulation left the physically meaningful regime: a MuJoCo warning (bad qpos/qvel/qacc,
/// full contact or constraint buffers), a non-finite state or a runaway velocity. The message names
/// the simulated time and the body.
struct DivergenceError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Divergence limits checked after every physics step.
struct DivergenceLimits {
  double max_linear_speed = 50.0;    ///< m/s of any body
  double max_angular_speed = 500.0;  ///< rad/s of any body
};

/// Owns an mjModel and its mjData. Loading, stepping and name lookup; renderers and simulated
/// devices hold a reference to it.
class MujocoWorld {
 public:
  /// Loads an MJCF file. `timestep` > 0 overrides the model's option/timestep (seconds).
  /// @throws ModelError naming the file with MuJoCo's message.
  explicit MujocoWorld(const std::filesystem::path& mjcf, double timestep = 0.0);
  /// A world on a copy of an already compiled model (see load_model); `mjcf` names it in messages.
  MujocoWorld(const mjModel& compiled, const std::filesystem::path& mjcf, double timestep = 0.0);
  ~MujocoWorld();
  MujocoWorld(const MujocoWorld&) = delete;
  MujocoWorld& operator=(const MujocoWorld&) = delete;

  /// Advances one physics step. @throws DivergenceError.
  void step();
  /// Recomputes derived quantities (positions, sensors) without advancing time.
  void forward();
  double time() const { return data_->time; }
  double timestep() const { return model_->opt.timestep; }

  const mjModel* model() const { return model_; }
  mjModel* mutable_model() { return model_; }
  const mjData* data() const { return data_; }
  mjData* mutable_data() { return data_; }
  const std::filesystem::path& file() const { return file_; }

  /// Id of a named object. @throws ModelError naming the file, the kind and the name when absent.
  int id(mjtObj type, const std::string& name) const;
  DivergenceLimits& limits() { return limits_; }

 private:
  void check_divergence(double step_start) const;

  std::filesystem::path file_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  DivergenceLimits limits_;
};

/// Compiles an MJCF file. @throws ModelError "file:line: MuJoCo: <MuJoCo's message>" (the line when
/// MuJoCo gives one) for a missing, unreadable, not well-formed or invalid model.
std::shared_ptr<const mjModel> load_model(const std::filesystem::path& mjcf);

/// load_model, remembered for the life of the process: a later call for the same file with the same
/// contents returns the same model (files it includes are not compared). Thread-safe.
std::shared_ptr<const mjModel> cached_model(const std::filesystem::path& mjcf);

/// The MuJoCo version string the library reports (for reports).
std::string mujoco_version();

}  // namespace twinrig::sim
