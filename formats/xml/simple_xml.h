#pragma once

// A small, strict XML reader for the files of other systems (Qualisys'
// .qca.txt calibrations, OpenSim's .osim models and setup files): elements,
// attributes, comments, the XML declaration and character data (each
// element's own text, entities decoded). No DTDs, no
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
  // The element's character data outside its children, concatenated
  // (whitespace kept: callers trim or split).
  std::string text;

  // The first child named `name`, or nullptr.
  const XmlElement* Child(const std::string& name) const;
  std::vector<const XmlElement*> Children(const std::string& name) const;
  // nullptr when absent.
  const std::string* Attribute(const std::string& name) const;
};

// The root element of `text`; `source_name` stands for the file in errors,
// `remedy` is what they tell the user to do.
std::unique_ptr<XmlElement> ParseXml(
    const std::string& text, const std::string& source_name,
    const std::string& remedy = "the file is not well-formed XML: repair it or write it again");

}  // namespace mc
