#include "formats/opensim/xml_fields.h"

#include <cctype>
#include <cstdlib>
#include <sstream>

#include "core/util/error.h"

namespace mc::opensim {
namespace {

std::string Trim(const std::string& text) {
  size_t begin = 0, end = text.size();
  while (begin < end && std::isspace(static_cast<unsigned char>(text[begin]))) ++begin;
  while (end > begin && std::isspace(static_cast<unsigned char>(text[end - 1]))) --end;
  return text.substr(begin, end - begin);
}

std::string Describe(const XmlElement& element) {
  const std::string name = XmlReader::Name(element);
  return "<" + element.name + (name.empty() ? "" : " name=\"" + name + "\"") + ">";
}

}  // namespace

void XmlReader::Fail(const XmlElement& element, const std::string& problem,
                     const std::string& remedy) const {
  throw InputError(source_, "line " + std::to_string(element.line),
                   Describe(element) + ": " + problem, remedy);
}

std::string XmlReader::Name(const XmlElement& element) {
  const std::string* name = element.Attribute("name");
  return name == nullptr ? "" : *name;
}

const XmlElement& XmlReader::RequiredChild(const XmlElement& parent,
                                           const std::string& name) const {
  const XmlElement* child = parent.Child(name);
  if (child == nullptr) {
    Fail(parent, "has no <" + name + ">", "add <" + name + "> (see OpenSim's documentation)");
  }
  return *child;
}

std::string XmlReader::Text(const XmlElement& element) const { return Trim(element.text); }

std::string XmlReader::ChildText(const XmlElement& parent, const std::string& name,
                                 const std::string& fallback) const {
  const XmlElement* child = parent.Child(name);
  return child == nullptr ? fallback : Text(*child);
}

std::vector<double> XmlReader::Numbers(const XmlElement& element) const {
  std::vector<double> values;
  std::istringstream in(element.text);
  std::string token;
  while (in >> token) {
    char* end = nullptr;
    const double value = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(value)) {
      Fail(element, "'" + token + "' is not a finite number", "write decimal numbers");
    }
    values.push_back(value);
  }
  return values;
}

double XmlReader::Number(const XmlElement& element) const {
  const std::vector<double> values = Numbers(element);
  if (values.size() != 1) {
    Fail(element, "holds " + std::to_string(values.size()) + " numbers, not 1", "write one number");
  }
  return values[0];
}

Eigen::Vector3d XmlReader::Vector3(const XmlElement& element) const {
  const std::vector<double> values = Numbers(element);
  if (values.size() != 3) {
    Fail(element, "holds " + std::to_string(values.size()) + " numbers, not 3",
         "write three numbers: x y z");
  }
  return Eigen::Vector3d(values[0], values[1], values[2]);
}

bool XmlReader::Bool(const XmlElement& element) const {
  const std::string text = Text(element);
  if (text == "true") return true;
  if (text == "false") return false;
  Fail(element, "'" + text + "' is neither true nor false", "write true or false");
}

}  // namespace mc::opensim
