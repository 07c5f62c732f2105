#pragma once
// An off-screen OpenGL context for MuJoCo's renderer. The GL library is opened on first use (dlopen), so
// that a command that never renders does not load Mesa, and the backend is a run-time choice.
#include <memory>

#include "twinrig/sim/rgbd_renderer.hpp"

namespace twinrig::sim {

class GlContext {
 public:
  virtual ~GlContext() = default;
  /// Makes the context current on the calling thread. @throws std::runtime_error if the driver refuses.
  virtual void make_current() = 0;
  /// A GL function of this context's library (glEnable, ...), for the few state changes the renderer
  /// makes around MuJoCo's own. @throws std::runtime_error naming the function when the library lacks it.
  virtual void* gl_function(const char* name) = 0;

  /// @throws std::runtime_error naming the library and call that failed (library missing, no display,
  /// no configuration, context refused).
  static std::unique_ptr<GlContext> create(GlBackend backend);
};

}  // namespace twinrig::sim
