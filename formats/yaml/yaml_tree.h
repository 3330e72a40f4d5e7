#pragma once

// A parsed YAML document as a compact read-only tree, built from yaml-cpp's
// parser events (YAML::Parser + an EventHandler) instead of yaml-cpp's own
// node tree (YAML::Load): the same scanner and parser, so the same syntax
// errors with the same marks, the same nodes in the same order with the same
// marks, but one array of plain nodes instead of a reference-counted node
// per value (yaml-cpp's tree building and freeing was ~40 % of a model's load).

#include <yaml-cpp/emitterstyle.h>
#include <yaml-cpp/mark.h>
#include <yaml-cpp/node/type.h>
#include <yaml-cpp/parser.h>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace mc::yaml {

class Node {
 public:
  // An undefined node (no document, or a key a mapping lacks).
  Node() = default;

  YAML::NodeType::value Type() const { return data() ? data()->type : YAML::NodeType::Undefined; }
  bool IsDefined() const { return data() != nullptr; }
  bool IsNull() const { return Type() == YAML::NodeType::Null; }
  bool IsScalar() const { return Type() == YAML::NodeType::Scalar; }
  bool IsSequence() const { return Type() == YAML::NodeType::Sequence; }
  bool IsMap() const { return Type() == YAML::NodeType::Map; }
  // Where the node starts (the anchored node's place for an alias); line -1
  // when undefined.
  YAML::Mark Mark() const { return data() ? data()->mark : YAML::Mark::null_mark(); }
  // Block or flow, for sequences and mappings.
  YAML::EmitterStyle::value Style() const {
    return data() ? data()->style : YAML::EmitterStyle::Default;
  }
  // The scalar's text as written; empty for anything else.
  const std::string& Scalar() const;
  // Items of a sequence, pairs of a mapping, else 0.
  size_t size() const;
  // The i-th item of a sequence.
  Node Item(size_t i) const { return Child(i); }
  // The key and the value of the i-th pair of a mapping, in file order.
  Node Key(size_t i) const { return Child(2 * i); }
  Node ValueAt(size_t i) const { return Child(2 * i + 1); }
  // The value of the first pair of a mapping whose key is the scalar `key`
  // (yaml-cpp's const operator[]); undefined when there is none.
  Node Find(const std::string& key) const;

  // The tree's storage (ReadNextDocument builds it).
  struct Data {
    YAML::NodeType::value type = YAML::NodeType::Null;
    YAML::EmitterStyle::value style = YAML::EmitterStyle::Default;
    YAML::Mark mark;
    std::string scalar;
    std::vector<int> children;  // items; keys and values interleaved for a map
  };
  using Tree = std::vector<Data>;
  Node(std::shared_ptr<const Tree> tree, int index) : tree_(std::move(tree)), index_(index) {}

 private:
  const Data* data() const { return tree_ ? &(*tree_)[index_] : nullptr; }
  Node Child(size_t i) const { return Node(tree_, data()->children[i]); }

  std::shared_ptr<const Tree> tree_;
  int index_ = 0;
};

// Reads the parser's next document into `*document` (its start mark into
// `*start`); false when there is none. yaml-cpp's exceptions pass through.
bool ReadNextDocument(YAML::Parser* parser, Node* document, YAML::Mark* start);

}  // namespace mc::yaml
