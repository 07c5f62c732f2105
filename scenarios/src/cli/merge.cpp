// `twinrig merge`: a sweep's output folder (shards) merged into summary.json, junit.xml and report.html.
#include <iostream>

#include "cli/command.hpp"
#include "twinrig/scenarios/sweep.hpp"

namespace twinrig::cli {
namespace {

class Merge : public Command {
 public:
  CLI::App* add(CLI::App& app) override {
    CLI::App* merge = app.add_subcommand("merge", "Merge a sweep's output folder (shards) into summary.json, junit.xml and report.html");
    merge->add_option("folder", dir_, "the sweep's --out folder")->required();
    return merge;
  }
  int run() override {
    const scenarios::MergeTally m = scenarios::merge_sweep(dir_);
    std::cout << "merged " << m.runs << " runs: " << m.passed << " passed, " << m.not_passed << " not passed, " << m.missing << " missing -> "
              << (dir_ / "summary.json").string() << ", junit.xml, report.html\n";
    return m.missing == 0 ? 0 : 1;
  }

 private:
  std::filesystem::path dir_;
};

}  // namespace

std::unique_ptr<Command> merge_command() { return std::make_unique<Merge>(); }

}  // namespace twinrig::cli
