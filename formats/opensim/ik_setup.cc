#include "formats/opensim/ik_setup.h"

#include "formats/opensim/xml_fields.h"
#include "formats/yaml/yaml_fields.h"

namespace mc {

IkSetup ParseIkSetup(const std::string& text, const std::string& source) {
  const std::unique_ptr<XmlElement> root = ParseXml(text, source);
  const opensim::XmlReader xml(source);
  if (root->name != "OpenSimDocument") {
    xml.Fail(*root, "is not an OpenSim document", "give an OpenSim IK setup file");
  }
  const XmlElement* tool = root->Child("InverseKinematicsTool");
  if (tool == nullptr) {
    xml.Fail(*root, "holds no <InverseKinematicsTool>", "give an OpenSim IK setup file");
  }
  IkSetup setup;
  setup.model_file = xml.ChildText(*tool, "model_file", "");
  setup.marker_file = xml.ChildText(*tool, "marker_file", "");
  setup.output_motion_file = xml.ChildText(*tool, "output_motion_file", "");
  if (const XmlElement* accuracy = tool->Child("accuracy")) setup.accuracy = xml.Number(*accuracy);
  if (const XmlElement* range = tool->Child("time_range")) {
    const std::vector<double> t = xml.Numbers(*range);
    if (t.size() != 2 || t[0] > t[1]) {
      xml.Fail(*range, "must be two times, start <= end",
               "write <time_range>start end</time_range>");
    }
    setup.start_time_s = t[0];
    setup.end_time_s = t[1];
  }
  const XmlElement* tasks = tool->Child("IKTaskSet");
  const XmlElement* objects = tasks != nullptr ? tasks->Child("objects") : nullptr;
  if (objects == nullptr) return setup;
  for (const auto& task : objects->children) {
    const std::string name = opensim::XmlReader::Name(*task);
    const bool apply = task->Child("apply") == nullptr || xml.Bool(*task->Child("apply"));
    const double weight = task->Child("weight") ? xml.Number(*task->Child("weight")) : 1.0;
    if (!(weight >= 0)) xml.Fail(*task, "has a negative weight", "use a weight >= 0");
    if (task->name == "IKMarkerTask") {
      setup.marker_tasks.push_back(IkMarkerTask{name, apply, weight});
    } else if (task->name == "IKCoordinateTask") {
      IkCoordinateTask c;
      c.name = name;
      c.apply = apply;
      c.weight = weight;
      const std::string type = xml.ChildText(*task, "value_type", "default_value");
      if (type == "manual_value") {
        c.use_default_value = false;
        c.value = task->Child("value") ? xml.Number(*task->Child("value")) : 0.0;
      } else if (type != "default_value") {
        if (apply) {
          xml.Fail(*task, "takes its values from '" + type + "', which is not supported",
                   "use value_type default_value or manual_value");
        }
      }
      setup.coordinate_tasks.push_back(c);
    } else {
      xml.Fail(*task, "is not an IKMarkerTask or IKCoordinateTask", "remove it");
    }
  }
  return setup;
}

IkSetup ReadIkSetupFile(const std::string& path) {
  return ParseIkSetup(yaml::ReadTextFile(path), path);
}

}  // namespace mc
