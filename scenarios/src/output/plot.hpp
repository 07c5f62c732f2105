#pragma once
// Line plots as PNG files for run reports (OpenCV drawing; no plotting library in Debian's C++ set
// that is worth the dependency for this).
#include <filesystem>
#include <string>
#include <vector>

namespace twinrig::scenarios {

struct Series {
  std::string name;
  std::vector<double> x, y;
  unsigned colour = 0x1f77b4;  ///< 0xRRGGBB
};

struct Panel {
  std::string title, x_label, y_label;
  std::vector<Series> series;
};

/// Writes the panels stacked vertically (each 900 x 260 px) to `path` atomically.
void write_plot(const std::filesystem::path& path, const std::vector<Panel>& panels);

}  // namespace twinrig::scenarios
