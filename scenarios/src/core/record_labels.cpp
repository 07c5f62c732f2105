#include "twinrig/scenarios/record_labels.hpp"

#include <sstream>
#include <stdexcept>

namespace twinrig::scenarios {
namespace {

struct Set {
  const char* name;
  bool RecordLabels::*flag;
};
const Set kSets[] = {{"tum", &RecordLabels::tum},   {"masks", &RecordLabels::masks}, {"full_masks", &RecordLabels::full_masks},
                     {"coco", &RecordLabels::coco}, {"bop", &RecordLabels::bop},     {"previews", &RecordLabels::previews}};

}  // namespace

const char* RecordLabels::names() { return "all, tum, masks, full_masks, coco, bop, previews"; }

RecordLabels RecordLabels::parse(const std::string& list) {
  if (list == "all") return {};
  RecordLabels out;
  for (const Set& s : kSets) out.*s.flag = false;
  std::istringstream in(list);
  int count = 0;
  for (std::string name; std::getline(in, name, ',');) {
    if (name == "all") {
      for (const Set& s : kSets) out.*s.flag = true;
      ++count;
      continue;
    }
    const Set* found = nullptr;
    for (const Set& s : kSets)
      if (name == s.name) found = &s;
    if (!found) throw std::invalid_argument("'" + name + "' is not a label set (" + names() + ")");
    out.*found->flag = true;
    ++count;
  }
  if (count == 0) throw std::invalid_argument("no label set given (" + std::string(names()) + ")");
  if (out.bop && !out.tum) throw std::invalid_argument("bop needs tum: BOP's rgb/ and depth/ are links to the footage's frames");
  return out;
}

std::string RecordLabels::to_string() const {
  std::string out;
  for (const Set& s : kSets)
    if (this->*s.flag) out += (out.empty() ? "" : ",") + std::string(s.name);
  return out;
}

}  // namespace twinrig::scenarios
