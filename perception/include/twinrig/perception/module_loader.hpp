#pragma once
// twinrig's run-time modules: the parts whose libraries are heavy to load (PCL, OpenCV's video I/O) are
// built as shared modules and opened on first use, so that a command that never needs them starts in
// milliseconds (docs/benchmarks.md).
#include <string>

namespace twinrig::perception {

/// The function `symbol` of module lib<name>.so, opened once per process from $TWINRIG_MODULE_DIR, the
/// build tree, <executable>/../<libdir>/twinrig or the install tree, whichever has it first.
/// @throws std::runtime_error naming the module and every path tried, or dlopen's message.
void* module_function(const std::string& name, const char* symbol);

}  // namespace twinrig::perception
