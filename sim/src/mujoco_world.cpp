#include "twinrig/sim/mujoco_world.hpp"

#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

namespace twinrig::sim {
namespace {

// MuJoCo reports errors through a global hook that by default exits the process; ours throws so
// the caller can name the file or the scenario. Warnings are collected per thread.
thread_local std::string last_warning;

void on_mujoco_error(const char* msg) { throw std::runtime_error(std::string("MuJoCo error: ") + msg); }
void on_mujoco_warning(const char* msg) { last_warning = msg; }

void install_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = on_mujoco_error;
    mju_user_warning = on_mujoco_warning;
  });
}

const char* warning_name(int w) {
  switch (w) {
    case mjWARN_INERTIA: return "singular inertia";
    case mjWARN_CONTACTFULL: return "contact buffer full";
    case mjWARN_CNSTRFULL: return "constraint buffer full";
    case mjWARN_VGEOMFULL: return "visual geom buffer full";
    case mjWARN_BADQPOS: return "bad number in qpos";
    case mjWARN_BADQVEL: return "bad number in qvel";
    case mjWARN_BADQACC: return "bad number in qacc (simulation unstable)";
    case mjWARN_BADCTRL: return "bad number in ctrl";
    default: return "warning";
  }
}

}  // namespace

std::string mujoco_version() { return mj_versionString(); }

namespace {

// MuJoCo's message on one line, and the model line it names (0: none). Its messages end with
// "Line number=N" (tinyxml), "line N" (the element) or "line = N" (the compiler); an include error
// nests the included file's message first, so the last one is the line in this file.
std::string model_error_message(const std::filesystem::path& mjcf, const std::string& mujoco) {
  std::string text;
  for (char c : mujoco) text += c == '\n' ? ' ' : c;
  while (!text.empty() && text.back() == ' ') text.pop_back();
  // The last "Line number=N", "line N" or "line = N" (found by hand: GCC 12's std::regex trips
  // -Wmaybe-uninitialized in the sanitizer build).
  long line = 0;
  std::size_t last_at = 0;
  for (const std::string key : {"Line number=", "line = ", "line "})
    for (std::size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + 1)) {
      std::size_t end = at + key.size(), digits = 0;
      while (end + digits < text.size() && std::isdigit(static_cast<unsigned char>(text[end + digits]))) ++digits;
      if (digits > 0 && digits < 10 && at >= last_at) line = std::stol(text.substr(end, digits)), last_at = at;
    }
  std::ostringstream msg;
  msg << mjcf.string();
  if (line > 0) msg << ":" << line;
  msg << ": MuJoCo: " << (text.empty() ? "cannot load the model" : text);
  return msg.str();
}

}  // namespace

std::shared_ptr<const mjModel> load_model(const std::filesystem::path& mjcf) {
  install_handlers();
  std::error_code ec;
  if (!std::filesystem::exists(mjcf, ec)) throw ModelError(mjcf.string() + ": no such model file");
  if (!std::filesystem::is_regular_file(mjcf, ec)) throw ModelError(mjcf.string() + ": not a file (an MJCF model file is expected)");
  char error[2048] = "";
  mjModel* m = nullptr;
  // MuJoCo 2.2 keeps the last parsed XML in a global (mj_saveLastXML): one compile at a time.
  static std::mutex compiling;
  std::lock_guard lock(compiling);
  try {
    m = mj_loadXML(mjcf.c_str(), nullptr, error, sizeof error);
  } catch (const std::exception& e) {
    throw ModelError(model_error_message(mjcf, e.what()));
  }
  if (!m) throw ModelError(model_error_message(mjcf, error));
  return std::shared_ptr<const mjModel>(m, [](const mjModel* p) { mj_deleteModel(const_cast<mjModel*>(p)); });
}

std::shared_ptr<const mjModel> cached_model(const std::filesystem::path& mjcf) {
  std::ifstream in(mjcf, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  std::error_code ec;
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(mjcf, ec);
  const std::string key = (ec ? mjcf : canonical).string() + '\0' + text.str();
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const mjModel>> cache;
  {
    std::lock_guard lock(mutex);
    if (const auto it = cache.find(key); it != cache.end()) return it->second;
  }
  auto model = load_model(mjcf);  // outside the cache's lock: compiling takes a while
  std::lock_guard lock(mutex);
  return cache.emplace(key, std::move(model)).first->second;
}

MujocoWorld::MujocoWorld(const std::filesystem::path& mjcf, double timestep) : MujocoWorld(*load_model(mjcf), mjcf, timestep) {}

MujocoWorld::MujocoWorld(const mjModel& compiled, const std::filesystem::path& mjcf, double timestep) : file_(mjcf) {
  install_handlers();
  model_ = mj_copyModel(nullptr, &compiled);
  if (!model_) throw ModelError(mjcf.string() + ": cannot copy the compiled model");
  if (timestep > 0) model_->opt.timestep = timestep;
  data_ = mj_makeData(model_);
  if (!data_) {
    mj_deleteModel(model_);
    throw ModelError(mjcf.string() + ": cannot allocate simulation data");
  }
  mj_forward(model_, data_);
}

MujocoWorld::~MujocoWorld() {
  if (data_) mj_deleteData(data_);
  if (model_) mj_deleteModel(model_);
}

void MujocoWorld::forward() { mj_forward(model_, data_); }

void MujocoWorld::step() {
  last_warning.clear();
  // MuJoCo resets the state (and the clock) when it finds a bad acceleration: remember the time.
  const double t = data_->time;
  try {
    mj_step(model_, data_);
  } catch (const std::exception& e) {
    std::ostringstream msg;
    msg << file_.string() << ": in the step from t = " << t << " s: " << e.what();
    throw DivergenceError(msg.str());
  }
  check_divergence(t);
}

int MujocoWorld::id(mjtObj type, const std::string& name) const {
  const int i = mj_name2id(model_, type, name.c_str());
  if (i < 0) {
    const char* kind = type == mjOBJ_BODY     ? "body"
                       : type == mjOBJ_GEOM   ? "geom"
                       : type == mjOBJ_SITE   ? "site"
                       : type == mjOBJ_CAMERA ? "camera"
                       : type == mjOBJ_JOINT  ? "joint"
                       : type == mjOBJ_LIGHT  ? "light"
                                              : "object";
    throw ModelError(file_.string() + ": no " + kind + " named '" + name + "'");
  }
  return i;
}

void MujocoWorld::check_divergence(double step_start) const {
  const auto fail = [&](int body, const std::string& why) {
    std::ostringstream msg;
    const char* name = body >= 0 ? mj_id2name(model_, mjOBJ_BODY, body) : nullptr;
    msg << file_.string() << ": simulation diverged in the step from t = " << step_start << " s";
    if (body >= 0) msg << " in body '" << (name ? name : ("#" + std::to_string(body))) << "'";
    msg << ": " << why;
    throw DivergenceError(msg.str());
  };
  // MuJoCo's own checks: it resets the state on a bad qacc and warns.
  for (int w : {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC, mjWARN_CONTACTFULL, mjWARN_CNSTRFULL}) {
    if (data_->warning[w].number > 0) {
      const int dof = data_->warning[w].lastinfo;
      const int body = (w == mjWARN_BADQACC || w == mjWARN_BADQVEL) && dof >= 0 && dof < model_->nv
                           ? model_->dof_bodyid[dof]
                           : -1;
      fail(body, std::string(warning_name(w)) + (last_warning.empty() ? "" : " (" + last_warning + ")"));
    }
  }
  // Non-finite or runaway body velocities (cvel: angular then linear, in the com frame).
  for (int b = 1; b < model_->nbody; ++b) {
    const mjtNum* v = data_->cvel + 6 * b;
    for (int k = 0; k < 6; ++k)
      if (!std::isfinite(v[k])) fail(b, "non-finite velocity");
    const double w = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const double l = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5]);
    if (l > limits_.max_linear_speed) fail(b, "linear speed " + std::to_string(l) + " m/s over the limit");
    if (w > limits_.max_angular_speed) fail(b, "angular speed " + std::to_string(w) + " rad/s over the limit");
  }
}

}  // namespace twinrig::sim
