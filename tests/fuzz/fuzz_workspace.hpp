#pragma once
// A scratch folder laid out like the repository for the fuzz harnesses: models/ and every shipped
// scenario linked in, so that an input's relative paths (../models/x.xml, ../camera_table.yaml) resolve.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace twinrig::fuzz {

inline const std::filesystem::path& workspace() {
  struct Workspace {
    std::filesystem::path dir;
    Workspace() {
      namespace fs = std::filesystem;
      dir = fs::temp_directory_path() / ("twinrig_fuzz_" + std::to_string(::getpid()));
      const fs::path source = TWINRIG_SOURCE_DIR;
      fs::create_directories(dir / "scenarios" / "sweeps");
      fs::create_directories(dir / "models");
      std::error_code ec;
      // Links to each entry, never to the folders themselves: inputs are written into these folders.
      for (const auto& e : fs::directory_iterator(source / "models")) fs::create_symlink(e.path(), dir / "models" / e.path().filename(), ec);
      for (const auto& e : fs::directory_iterator(source / "scenarios"))
        if (e.path().extension() == ".yaml") fs::create_symlink(e.path(), dir / "scenarios" / e.path().filename(), ec);
    }
    ~Workspace() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  };
  static const Workspace w;
  return w.dir;
}

inline std::filesystem::path write(const std::filesystem::path& file, std::string_view text) {
  std::ofstream(file, std::ios::binary | std::ios::trunc).write(text.data(), static_cast<std::streamsize>(text.size()));
  return file;
}

}  // namespace twinrig::fuzz
