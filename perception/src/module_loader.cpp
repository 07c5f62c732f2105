#include "twinrig/perception/module_loader.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <stdexcept>
#include <vector>

namespace twinrig::perception {
namespace {

std::vector<std::filesystem::path> module_dirs() {
  std::vector<std::filesystem::path> dirs;
  if (const char* dir = std::getenv("TWINRIG_MODULE_DIR"); dir && *dir) dirs.emplace_back(dir);
  dirs.emplace_back(TWINRIG_BUILD_MODULE_DIR);
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back(exe.parent_path().parent_path() / TWINRIG_INSTALL_LIBDIR / "twinrig");
  dirs.emplace_back(TWINRIG_INSTALL_MODULE_DIR);
  return dirs;
}

}  // namespace

void* module_function(const std::string& name, const char* symbol) {
  static std::mutex mutex;
  static std::map<std::string, void*> opened;
  const std::lock_guard lock(mutex);
  void*& handle = opened[name];
  if (!handle) {
    std::string tried;
    for (const auto& dir : module_dirs()) {
      const std::filesystem::path file = dir / ("lib" + name + ".so");
      std::error_code ec;
      if (!std::filesystem::exists(file, ec)) {
        tried += " " + file.string();
        continue;
      }
      handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);  // never closed: its code stays in use
      if (!handle) throw std::runtime_error("module " + file.string() + ": " + dlerror());
      break;
    }
    if (!handle) throw std::runtime_error("twinrig module lib" + name + ".so is not installed (tried" + tried + ")");
  }
  void* f = dlsym(handle, symbol);
  if (!f) throw std::runtime_error("module lib" + name + ".so has no " + symbol);
  return f;
}

}  // namespace twinrig::perception
