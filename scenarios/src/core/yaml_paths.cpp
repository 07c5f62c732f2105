#include "core/yaml_paths.hpp"

#include <algorithm>
#include <cctype>
#include <stdexcept>

namespace twinrig::scenarios {

std::string describe(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a mapping";
  return "nothing";
}

bool is_key_path(const std::string& k) {
  if (k.empty() || k.front() == '.' || k.back() == '.' || k.find("..") != std::string::npos) return false;
  return std::all_of(k.begin(), k.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-'; });
}

std::vector<std::string> split_key_path(const std::string& path) {
  std::vector<std::string> parts;
  for (std::size_t start = 0;;) {
    const auto dot = path.find('.', start);
    parts.push_back(path.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) return parts;
    start = dot + 1;
  }
}

std::optional<YAML::Node> find_key(const YAML::Node& root, const std::string& path) {
  // Node::operator= writes through the handle; reset() rebinds it, leaving the document as it is.
  YAML::Node node;
  node.reset(root);
  for (const std::string& part : split_key_path(path)) {
    if (!node.IsMap()) return std::nullopt;
    bool found = false;
    for (const auto& kv : node)
      if (!found && kv.first.IsScalar() && kv.first.Scalar() == part) {
        node.reset(kv.second);
        found = true;
      }
    if (!found) return std::nullopt;
  }
  return node;
}

void set_key(YAML::Node& root, const std::string& path, const YAML::Node& value) {
  const std::vector<std::string> keys = split_key_path(path);
  for (const auto& k : keys)
    if (k.empty()) throw std::invalid_argument("empty key in the path");
  std::vector<YAML::Node> chain{root};
  for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
    YAML::Node next = chain.back()[keys[i]];
    if (next && !next.IsMap()) throw std::invalid_argument("'" + keys[i] + "' is not a mapping");
    if (!next) {
      chain.back()[keys[i]] = YAML::Node(YAML::NodeType::Map);
      next = chain.back()[keys[i]];
    }
    chain.push_back(next);
  }
  chain.back()[keys.back()] = value;
}

}  // namespace twinrig::scenarios
