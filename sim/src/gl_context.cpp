#include "gl_context.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>
#include <dlfcn.h>

#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace twinrig::sim {
namespace {

// Opens `soname` once per process into the global scope (MuJoCo's GL loader then finds the library's
// GetProcAddress there) and resolves the functions the context needs.
void* open_library(const char* soname, const char* package) {
  void* h = dlopen(soname, RTLD_NOW | RTLD_GLOBAL);
  if (!h) throw std::runtime_error(std::string("cannot load ") + soname + " (" + dlerror() + "; is " + package + " installed?)");
  return h;
}

template <typename F>
F symbol(void* library, const char* soname, const char* name) {
  void* f = dlsym(library, name);
  if (!f) throw std::runtime_error(std::string(soname) + " has no " + name);
  return reinterpret_cast<F>(f);
}

// ---- OSMesa: Mesa's software rasteriser into a client buffer (MuJoCo draws into its own FBO).
struct OsMesaApi {
  static constexpr const char* kSoname = "libOSMesa.so.8";
  decltype(&OSMesaCreateContextExt) create_context = nullptr;
  decltype(&OSMesaMakeCurrent) make_current = nullptr;
  decltype(&OSMesaDestroyContext) destroy_context = nullptr;
  decltype(&OSMesaGetProcAddress) get_proc_address = nullptr;

  static const OsMesaApi& get() {
    static std::once_flag once;
    static OsMesaApi api;
    std::call_once(once, [] {
      void* h = open_library(kSoname, "libosmesa6");
      api.create_context = symbol<decltype(&OSMesaCreateContextExt)>(h, kSoname, "OSMesaCreateContextExt");
      api.make_current = symbol<decltype(&OSMesaMakeCurrent)>(h, kSoname, "OSMesaMakeCurrent");
      api.destroy_context = symbol<decltype(&OSMesaDestroyContext)>(h, kSoname, "OSMesaDestroyContext");
      api.get_proc_address = symbol<decltype(&OSMesaGetProcAddress)>(h, kSoname, "OSMesaGetProcAddress");
    });
    return api;
  }
};

class OsMesaContext final : public GlContext {
 public:
  OsMesaContext() : api_(OsMesaApi::get()), window_(4) {
    context_ = api_.create_context(OSMESA_RGBA, 24, 8, 0, nullptr);
    if (!context_) throw std::runtime_error("OSMesa: cannot create a context");
  }
  ~OsMesaContext() override {
    api_.make_current(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
    api_.destroy_context(context_);
  }
  void make_current() override {
    if (!api_.make_current(context_, window_.data(), GL_UNSIGNED_BYTE, 1, 1))
      throw std::runtime_error("OSMesa: cannot make the context current");
  }
  void* gl_function(const char* name) override {
    void* f = reinterpret_cast<void*>(api_.get_proc_address(name));
    if (!f) throw std::runtime_error(std::string("OSMesa: no GL function ") + name);
    return f;
  }

 private:
  const OsMesaApi& api_;
  std::vector<unsigned char> window_;  // OSMesa's 1x1 default framebuffer
  OSMesaContext context_ = nullptr;
};

// ---- EGL without a window system: Mesa's surfaceless platform (llvmpipe on a CPU, the GPU's driver
// where there is one), a desktop OpenGL compatibility context (MuJoCo 2.2.2 uses fixed-function GL) and
// no surface (MuJoCo draws into its own FBO).
struct EglApi {
  static constexpr const char* kSoname = "libEGL.so.1";
  PFNEGLGETPROCADDRESSPROC get_proc_address = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC get_platform_display = nullptr;
  PFNEGLINITIALIZEPROC initialize = nullptr;
  PFNEGLCHOOSECONFIGPROC choose_config = nullptr;
  PFNEGLBINDAPIPROC bind_api = nullptr;
  PFNEGLCREATECONTEXTPROC create_context = nullptr;
  PFNEGLMAKECURRENTPROC make_current = nullptr;
  PFNEGLDESTROYCONTEXTPROC destroy_context = nullptr;
  PFNEGLGETERRORPROC get_error = nullptr;
  EGLDisplay display = EGL_NO_DISPLAY;

  static const EglApi& get() {
    static std::once_flag once;
    static EglApi api;
    std::call_once(once, [] { api.open(); });
    return api;
  }
  std::string error(const char* call) const {
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", static_cast<unsigned>(get_error()));
    return std::string("EGL: ") + call + " failed (error " + code + ")";
  }

 private:
  void open() {
    void* h = open_library(kSoname, "libegl1 and libegl-mesa0");
    get_proc_address = symbol<PFNEGLGETPROCADDRESSPROC>(h, kSoname, "eglGetProcAddress");
    initialize = symbol<PFNEGLINITIALIZEPROC>(h, kSoname, "eglInitialize");
    choose_config = symbol<PFNEGLCHOOSECONFIGPROC>(h, kSoname, "eglChooseConfig");
    bind_api = symbol<PFNEGLBINDAPIPROC>(h, kSoname, "eglBindAPI");
    create_context = symbol<PFNEGLCREATECONTEXTPROC>(h, kSoname, "eglCreateContext");
    make_current = symbol<PFNEGLMAKECURRENTPROC>(h, kSoname, "eglMakeCurrent");
    destroy_context = symbol<PFNEGLDESTROYCONTEXTPROC>(h, kSoname, "eglDestroyContext");
    get_error = symbol<PFNEGLGETERRORPROC>(h, kSoname, "eglGetError");
    get_platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(get_proc_address("eglGetPlatformDisplayEXT"));
    if (!get_platform_display) throw std::runtime_error("EGL: no eglGetPlatformDisplayEXT (EGL_EXT_platform_base)");
    display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display == EGL_NO_DISPLAY) throw std::runtime_error(error("eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA)"));
    EGLint major = 0, minor = 0;
    if (!initialize(display, &major, &minor)) throw std::runtime_error(error("eglInitialize"));
    if (!bind_api(EGL_OPENGL_API)) throw std::runtime_error(error("eglBindAPI(EGL_OPENGL_API)"));
  }
};

class EglContext final : public GlContext {
 public:
  EglContext() : api_(EglApi::get()) {
    const EGLint attributes[] = {EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8,
                                 EGL_DEPTH_SIZE, 24, EGL_STENCIL_SIZE, 8,
                                 EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, 0, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint found = 0;
    if (!api_.choose_config(api_.display, attributes, &config, 1, &found)) throw std::runtime_error(api_.error("eglChooseConfig"));
    if (found < 1) throw std::runtime_error("EGL: no RGBA8 / depth 24 / stencil 8 desktop OpenGL configuration");
    // eglBindAPI is per thread: bind again on the thread that creates the context.
    if (!api_.bind_api(EGL_OPENGL_API)) throw std::runtime_error(api_.error("eglBindAPI(EGL_OPENGL_API)"));
    context_ = api_.create_context(api_.display, config, EGL_NO_CONTEXT, nullptr);
    if (context_ == EGL_NO_CONTEXT) throw std::runtime_error(api_.error("eglCreateContext"));
  }
  ~EglContext() override {
    api_.make_current(api_.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    api_.destroy_context(api_.display, context_);
  }
  void make_current() override {
    if (!api_.make_current(api_.display, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
      throw std::runtime_error(api_.error("eglMakeCurrent (surfaceless)"));
  }
  void* gl_function(const char* name) override {
    void* f = reinterpret_cast<void*>(api_.get_proc_address(name));
    if (!f) throw std::runtime_error(std::string("EGL: no GL function ") + name);
    return f;
  }

 private:
  const EglApi& api_;
  EGLContext context_ = EGL_NO_CONTEXT;
};

}  // namespace

std::unique_ptr<GlContext> GlContext::create(GlBackend backend) {
  switch (backend) {
    case GlBackend::osmesa: return std::make_unique<OsMesaContext>();
    case GlBackend::egl: return std::make_unique<EglContext>();
  }
  throw std::invalid_argument("unknown GL backend");
}

}  // namespace twinrig::sim
