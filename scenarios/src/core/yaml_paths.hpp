#pragma once
// Dotted key paths into YAML documents ("task.gains.kp"), shared by the scenario loader's --set, sweeps
// and tuning, and the words error messages use for a node.
#include <yaml-cpp/yaml.h>

#include <optional>
#include <string>
#include <vector>

namespace twinrig::scenarios {

/// What a node is, for an error message: its text in quotes, "a list", "a mapping" or "nothing".
std::string describe(const YAML::Node& node);

/// A well-formed dotted key path: letters, digits, '_' and '-' in parts joined by single dots.
bool is_key_path(const std::string& path);

/// The parts of a dotted key path; "a..b" gives an empty part, which callers reject.
std::vector<std::string> split_key_path(const std::string& path);

/// The node at a dotted key path when every part is there; the document is left as it is.
std::optional<YAML::Node> find_key(const YAML::Node& root, const std::string& path);

/// Sets `value` at a dotted key path, creating the mappings along it.
/// @throws std::invalid_argument "'<part>' is not a mapping" or "empty key in the path".
void set_key(YAML::Node& root, const std::string& path, const YAML::Node& value);

}  // namespace twinrig::scenarios
