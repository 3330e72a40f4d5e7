#pragma once

// Reading values out of OpenSim XML elements, every mistake an InputError
// naming the file, the line and the element.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "formats/xml/simple_xml.h"

namespace mc::opensim {

class XmlReader {
 public:
  explicit XmlReader(std::string source) : source_(std::move(source)) {}

  const std::string& source() const { return source_; }
  [[noreturn]] void Fail(const XmlElement& element, const std::string& problem,
                         const std::string& remedy) const;

  // The child's trimmed text; Required fails when the child is absent.
  const XmlElement& RequiredChild(const XmlElement& parent, const std::string& name) const;
  std::string Text(const XmlElement& element) const;
  std::string ChildText(const XmlElement& parent, const std::string& name,
                        const std::string& fallback) const;
  std::vector<double> Numbers(const XmlElement& element) const;
  double Number(const XmlElement& element) const;
  Eigen::Vector3d Vector3(const XmlElement& element) const;
  bool Bool(const XmlElement& element) const;
  // The name="..." attribute (empty when absent).
  static std::string Name(const XmlElement& element);

 private:
  std::string source_;
};

}  // namespace mc::opensim
