#pragma once

// A small, strict XML reader for the calibration exports of other systems
// (Qualisys' .qca.txt): elements, attributes, comments, the XML declaration
// and character data (kept only as whitespace-insensitive text). No DTDs, no
// namespaces, no CDATA; entities: the five predefined ones and numeric
// character references. Anything else, and every nesting error, is an
// InputError naming the file and the line.

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace mc {

struct XmlElement {
  std::string name;
  int line = 0;  // where its start tag begins
  std::map<std::string, std::string> attributes;
  std::vector<std::unique_ptr<XmlElement>> children;

  // The first child named `name`, or nullptr.
  const XmlElement* Child(const std::string& name) const;
  std::vector<const XmlElement*> Children(const std::string& name) const;
  // nullptr when absent.
  const std::string* Attribute(const std::string& name) const;
};

// The root element of `text`; `source_name` stands for the file in errors.
std::unique_ptr<XmlElement> ParseXml(const std::string& text, const std::string& source_name);

}  // namespace mc
