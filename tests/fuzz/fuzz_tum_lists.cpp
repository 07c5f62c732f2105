// libFuzzer harness: the TUM list parsers (rgb.txt / depth.txt, associations.txt) and associate.py's
// pairing on what they read. They may only throw std::runtime_error.
#include <stdexcept>
#include <string>

#include "fuzz_workspace.hpp"
#include "twinrig/perception/tum_dataset.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace twinrig::perception;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto list = parse_tum_list(text, "rgb.txt");
    std::vector<double> a, b;
    for (std::size_t i = 0; i < list.size(); ++i) (i % 2 ? a : b).push_back(list[i].t);
    const auto pairs = associate_by_time(a, b);
    if (pairs.size() > std::min(a.size(), b.size())) __builtin_trap();
  } catch (const std::runtime_error&) {
  }
  try {
    parse_tum_associations(text, "associations.txt");
  } catch (const std::runtime_error&) {
  }
  return 0;
}
