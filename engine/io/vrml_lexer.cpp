#include "engine/io/detail/vrml_lexer.h"

#include "engine/io/detail/text_scanner.h"

namespace countershade::detail {
namespace {

bool is_separator(char c) {
  return is_blank(c) || c == '\n' || c == ',';
}
bool ends_word(char c) {
  return is_separator(c) || c == '#' || c == '"' || c == '{' || c == '}' || c == '[' || c == ']';
}

}  // namespace

VrmlLexer::VrmlLexer(std::string_view text, std::string_view name) : text_(text), name_(name) {
  next_ = scan();
}

Token VrmlLexer::take() {
  Token token = next_;
  next_ = scan();
  return token;
}

void VrmlLexer::fail(std::uint64_t line, const std::string& message) const {
  fail_at_line(name_, line, message);
}

Token VrmlLexer::scan() {
  while (pos_ < text_.size()) {
    const char c = text_[pos_];
    if (c == '\n') ++line_;
    if (c == '#') {
      while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    } else if (is_separator(c)) {
      ++pos_;
    } else {
      break;
    }
  }
  Token token{TokenKind::end, {}, line_};
  if (pos_ >= text_.size()) return token;
  const std::size_t start = pos_;
  switch (text_[pos_]) {
    case '{':
      token.kind = TokenKind::open_brace;
      break;
    case '}':
      token.kind = TokenKind::close_brace;
      break;
    case '[':
      token.kind = TokenKind::open_bracket;
      break;
    case ']':
      token.kind = TokenKind::close_bracket;
      break;
    case '"':
      return string_token();
    default:
      while (pos_ < text_.size() && !ends_word(text_[pos_])) ++pos_;
      token.kind = TokenKind::word;
      token.text = text_.substr(start, pos_ - start);
      return token;
  }
  token.text = text_.substr(pos_++, 1);
  return token;
}

Token VrmlLexer::string_token() {
  Token token{TokenKind::string, {}, line_};
  const std::size_t start = ++pos_;
  while (pos_ < text_.size() && text_[pos_] != '"') {
    if (text_[pos_] == '\\' && pos_ + 1 < text_.size()) ++pos_;
    if (text_[pos_] == '\n') ++line_;
    ++pos_;
  }
  if (pos_ >= text_.size()) fail(token.line, "string not closed before the end of the file");
  token.text = text_.substr(start, pos_ - start);
  ++pos_;
  return token;
}

std::string describe(const Token& token) {
  switch (token.kind) {
    case TokenKind::end:
      return "the end of the file";
    case TokenKind::string:
      return "a string";
    default:
      return quoted(token.text);
  }
}

}  // namespace countershade::detail
