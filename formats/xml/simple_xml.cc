#include "formats/xml/simple_xml.h"

#include <cctype>
#include <cstdint>

#include "core/util/error.h"

namespace mc {

const XmlElement* XmlElement::Child(const std::string& child_name) const {
  for (const auto& child : children) {
    if (child->name == child_name) return child.get();
  }
  return nullptr;
}

std::vector<const XmlElement*> XmlElement::Children(const std::string& child_name) const {
  std::vector<const XmlElement*> found;
  for (const auto& child : children) {
    if (child->name == child_name) found.push_back(child.get());
  }
  return found;
}

const std::string* XmlElement::Attribute(const std::string& attribute) const {
  const auto it = attributes.find(attribute);
  return it == attributes.end() ? nullptr : &it->second;
}

namespace {

bool IsNameStart(char c) {
  return std::isalpha(static_cast<unsigned char>(c)) || c == '_' || c == ':' ||
         static_cast<unsigned char>(c) >= 0x80;
}
bool IsNameChar(char c) {
  return IsNameStart(c) || std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '.';
}

class Parser {
 public:
  Parser(const std::string& text, const std::string& source, const std::string& remedy)
      : text_(text), source_(source), remedy_(remedy) {}

  std::unique_ptr<XmlElement> Document() {
    if (StartsWith("\xEF\xBB\xBF")) pos_ = 3;  // a UTF-8 byte order mark
    SkipMisc();
    if (AtEnd()) Fail("there is no root element (the file is empty)");
    if (!StartsWith("<") || StartsWith("</")) Fail("expected the root element's start tag");
    std::unique_ptr<XmlElement> root = Element();
    SkipMisc();
    if (!AtEnd()) Fail("unexpected content after the root element </" + root->name + ">");
    return root;
  }

 private:
  [[noreturn]] void Fail(const std::string& problem) const {
    throw InputError(source_, "line " + std::to_string(line_), problem, remedy_);
  }
  bool AtEnd() const { return pos_ >= text_.size(); }
  bool StartsWith(const char* prefix) const {
    return text_.compare(pos_, std::char_traits<char>::length(prefix), prefix) == 0;
  }
  void Advance(size_t n = 1) {
    for (size_t i = 0; i < n && pos_ < text_.size(); ++i) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  void SkipSpace() {
    while (!AtEnd() && std::isspace(static_cast<unsigned char>(text_[pos_]))) Advance();
  }
  // Skips up to and including `terminator`; fails with `what` if it never comes.
  void SkipPast(const char* terminator, const std::string& what) {
    const size_t end = text_.find(terminator, pos_);
    if (end == std::string::npos) Fail(what + " is not closed with '" + terminator + "'");
    Advance(end + std::char_traits<char>::length(terminator) - pos_);
  }
  // Whitespace, comments, processing instructions (the XML declaration).
  void SkipMisc() {
    for (;;) {
      SkipSpace();
      if (StartsWith("<!--")) {
        SkipPast("-->", "a comment");
      } else if (StartsWith("<?")) {
        SkipPast("?>", "the declaration '<?'");
      } else if (StartsWith("<!")) {
        Fail("DOCTYPE and CDATA sections are not supported");
      } else {
        return;
      }
    }
  }
  std::string Name() {
    if (AtEnd() || !IsNameStart(text_[pos_])) Fail("expected a name");
    const size_t begin = pos_;
    while (!AtEnd() && IsNameChar(text_[pos_])) Advance();
    return text_.substr(begin, pos_ - begin);
  }
  void AppendUtf8(uint32_t code, std::string* out) {
    if (code == 0 || code > 0x10FFFF) Fail("a character reference is out of range");
    if (code < 0x80) {
      *out += static_cast<char>(code);
    } else if (code < 0x800) {
      *out += static_cast<char>(0xC0 | (code >> 6));
      *out += static_cast<char>(0x80 | (code & 0x3F));
    } else if (code < 0x10000) {
      *out += static_cast<char>(0xE0 | (code >> 12));
      *out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
      *out += static_cast<char>(0x80 | (code & 0x3F));
    } else {
      *out += static_cast<char>(0xF0 | (code >> 18));
      *out += static_cast<char>(0x80 | ((code >> 12) & 0x3F));
      *out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
      *out += static_cast<char>(0x80 | (code & 0x3F));
    }
  }
  // At '&': decodes one entity into `out`.
  void Entity(std::string* out) {
    const size_t end = text_.find(';', pos_);
    if (end == std::string::npos || end - pos_ > 12) Fail("an '&' does not start an entity");
    const std::string entity = text_.substr(pos_ + 1, end - pos_ - 1);
    if (entity == "amp")
      *out += '&';
    else if (entity == "lt")
      *out += '<';
    else if (entity == "gt")
      *out += '>';
    else if (entity == "quot")
      *out += '"';
    else if (entity == "apos")
      *out += '\'';
    else if (entity.size() > 1 && entity[0] == '#') {
      const bool hex = entity[1] == 'x';
      const std::string digits = entity.substr(hex ? 2 : 1);
      if (digits.empty()) Fail("the character reference &" + entity + "; has no digits");
      uint32_t code = 0;
      for (char c : digits) {
        const bool ok = hex ? std::isxdigit(static_cast<unsigned char>(c))
                            : std::isdigit(static_cast<unsigned char>(c));
        if (!ok) Fail("the character reference &" + entity + "; is not a number");
        code = code * (hex ? 16 : 10) +
               static_cast<uint32_t>(std::isdigit(static_cast<unsigned char>(c))
                                         ? c - '0'
                                         : std::tolower(static_cast<unsigned char>(c)) - 'a' + 10);
        if (code > 0x10FFFF) Fail("the character reference &" + entity + "; is out of range");
      }
      AppendUtf8(code, out);
    } else {
      Fail("unknown entity &" + entity + ";");
    }
    Advance(end + 1 - pos_);
  }
  std::string AttributeValue() {
    if (AtEnd() || (text_[pos_] != '"' && text_[pos_] != '\'')) {
      Fail("an attribute's value must be quoted");
    }
    const char quote = text_[pos_];
    Advance();
    std::string value;
    while (!AtEnd() && text_[pos_] != quote) {
      if (text_[pos_] == '<') Fail("'<' inside an attribute value");
      if (text_[pos_] == '&') {
        Entity(&value);
      } else {
        value += text_[pos_];
        Advance();
      }
    }
    if (AtEnd()) Fail("an attribute value is not closed");
    Advance();
    return value;
  }
  // At '<' of a start tag: the element with its whole content.
  std::unique_ptr<XmlElement> Element() {
    if (++depth_ > 64) Fail("elements are nested more than 64 deep");
    auto element = std::make_unique<XmlElement>();
    element->line = line_;
    Advance();  // '<'
    element->name = Name();
    for (;;) {
      const size_t before = pos_;
      SkipSpace();
      if (AtEnd()) Fail("the start tag <" + element->name + "> is not closed");
      if (StartsWith("/>")) {
        Advance(2);
        --depth_;
        return element;
      }
      if (text_[pos_] == '>') {
        Advance();
        break;
      }
      if (pos_ == before) Fail("attributes of <" + element->name + "> must be separated by spaces");
      const int attribute_line = line_;
      const std::string attribute = Name();
      SkipSpace();
      if (AtEnd() || text_[pos_] != '=') Fail("attribute '" + attribute + "' has no '=' and value");
      Advance();
      SkipSpace();
      const std::string value = AttributeValue();
      if (!element->attributes.emplace(attribute, value).second) {
        line_ = attribute_line;
        Fail("<" + element->name + "> has the attribute '" + attribute + "' twice");
      }
    }
    // Content: child elements, comments, text, until the end tag.
    for (;;) {
      if (AtEnd()) {
        line_ = element->line;
        Fail("<" + element->name + "> is never closed (no </" + element->name + ">)");
      }
      if (StartsWith("</")) {
        Advance(2);
        const std::string closing = Name();
        if (closing != element->name) {
          Fail("</" + closing + "> closes <" + element->name + "> (opened on line " +
               std::to_string(element->line) + ")");
        }
        SkipSpace();
        if (AtEnd() || text_[pos_] != '>') Fail("the end tag </" + closing + "> is not closed");
        Advance();
        --depth_;
        return element;
      }
      if (StartsWith("<!--")) {
        SkipPast("-->", "a comment");
      } else if (StartsWith("<?")) {
        SkipPast("?>", "a processing instruction");
      } else if (StartsWith("<!")) {
        Fail("DOCTYPE and CDATA sections are not supported");
      } else if (text_[pos_] == '<') {
        element->children.push_back(Element());
      } else if (text_[pos_] == '&') {
        Entity(&element->text);
      } else {
        element->text += text_[pos_];
        Advance();
      }
    }
  }

  const std::string& text_;
  const std::string& source_;
  const std::string& remedy_;
  size_t pos_ = 0;
  int line_ = 1;
  int depth_ = 0;
};

}  // namespace

std::unique_ptr<XmlElement> ParseXml(const std::string& text, const std::string& source_name,
                                     const std::string& remedy) {
  return Parser(text, source_name, remedy).Document();
}

}  // namespace mc
