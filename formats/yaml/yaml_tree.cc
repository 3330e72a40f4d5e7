#include "formats/yaml/yaml_tree.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/exceptions.h>

namespace mc::yaml {
namespace {

// Builds the tree as yaml-cpp's NodeBuilder builds its nodes: each event's
// mark, anchors registered when their node starts, an alias the anchored
// node itself, children in the order they come.
class TreeBuilder : public YAML::EventHandler {
 public:
  explicit TreeBuilder(Node::Tree* tree) : tree_(tree) {}

  int root() const { return root_; }
  const YAML::Mark& start() const { return start_; }

  void OnDocumentStart(const YAML::Mark& mark) override { start_ = mark; }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    Attach(Add(YAML::NodeType::Null, mark, anchor, YAML::EmitterStyle::Default));
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    // The parser refuses an unknown anchor before this.
    if (anchor >= anchors_.size() || anchors_[anchor] < 0) {
      throw YAML::ParserException(mark, YAML::ErrorMsg::UNKNOWN_ANCHOR);
    }
    Attach(anchors_[anchor]);
  }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                const std::string& value) override {
    const int index = Add(YAML::NodeType::Scalar, mark, anchor, YAML::EmitterStyle::Default);
    (*tree_)[index].scalar = value;
    Attach(index);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value style) override {
    Open(Add(YAML::NodeType::Sequence, mark, anchor, style));
  }
  void OnSequenceEnd() override { stack_.pop_back(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value style) override {
    Open(Add(YAML::NodeType::Map, mark, anchor, style));
  }
  void OnMapEnd() override { stack_.pop_back(); }

 private:
  int Add(YAML::NodeType::value type, const YAML::Mark& mark, YAML::anchor_t anchor,
          YAML::EmitterStyle::value style) {
    const int index = static_cast<int>(tree_->size());
    Node::Data& data = tree_->emplace_back();
    data.type = type;
    data.style = style;
    data.mark = mark;
    if (anchor != YAML::NullAnchor) {
      if (anchors_.size() <= anchor) anchors_.resize(anchor + 1, -1);
      anchors_[anchor] = index;
    }
    return index;
  }
  void Attach(int index) {
    if (stack_.empty()) {
      root_ = index;
    } else {
      (*tree_)[stack_.back()].children.push_back(index);
    }
  }
  void Open(int index) {
    Attach(index);
    stack_.push_back(index);
  }

  Node::Tree* tree_;
  std::vector<int> stack_;
  std::vector<int> anchors_;
  int root_ = -1;
  YAML::Mark start_ = YAML::Mark::null_mark();
};

}  // namespace

const std::string& Node::Scalar() const {
  static const std::string kEmpty;
  return IsScalar() ? data()->scalar : kEmpty;
}

size_t Node::size() const {
  if (IsSequence()) return data()->children.size();
  if (IsMap()) return data()->children.size() / 2;
  return 0;
}

Node Node::Find(const std::string& key) const {
  if (!IsMap()) return Node();
  for (size_t i = 0; i < size(); ++i) {
    const Node k = Key(i);
    if (k.IsScalar() && k.Scalar() == key) return ValueAt(i);
  }
  return Node();
}

bool ReadNextDocument(YAML::Parser* parser, Node* document, YAML::Mark* start) {
  auto tree = std::make_shared<Node::Tree>();
  TreeBuilder builder(tree.get());
  if (!parser->HandleNextDocument(builder)) return false;
  *start = builder.start();
  // A document always holds a node (an empty one is null); guard anyway.
  *document = builder.root() < 0 ? Node() : Node(std::move(tree), builder.root());
  return true;
}

}  // namespace mc::yaml
