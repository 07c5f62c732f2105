// Run-time modules (module_loader.hpp): found in the build tree, a missing one or symbol named.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "twinrig/perception/module_loader.hpp"

using twinrig::perception::module_function;

TEST(ModuleLoader, OpensTheBuildTreesModules) {
  EXPECT_NE(module_function("twinrig_pcl_ops", "twinrig_pcl_ops_api"), nullptr);
  // Asked again: the same module, opened once.
  EXPECT_EQ(module_function("twinrig_pcl_ops", "twinrig_pcl_ops_api"), module_function("twinrig_pcl_ops", "twinrig_pcl_ops_api"));
}

TEST(ModuleLoader, AMissingModuleOrSymbolIsNamed) {
  try {
    module_function("twinrig_no_such_module", "entry");
    FAIL() << "a missing module was opened";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("libtwinrig_no_such_module.so is not installed"), std::string::npos) << what;
    EXPECT_NE(what.find("lib/twinrig/libtwinrig_no_such_module.so"), std::string::npos) << what;  // the paths tried
  }
  try {
    module_function("twinrig_pcl_ops", "no_such_function");
    FAIL() << "a missing symbol was found";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("has no no_such_function"), std::string::npos) << e.what();
  }
}
