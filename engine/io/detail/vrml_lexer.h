#pragma once
// VRML 2.0's lexical rules for engine/io/vrml_reader.cpp: commas are blanks, '#' starts a
// comment outside strings, strings are double-quoted with backslash escapes and may span
// lines; every token carries its line for error messages.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace countershade::detail {

enum class TokenKind { word, string, open_brace, close_brace, open_bracket, close_bracket, end };

struct Token {
  TokenKind kind = TokenKind::end;
  std::string_view text;  // a word, a string's contents, or the one bracket character
  std::uint64_t line = 1;
};

class VrmlLexer {
 public:
  /// text must outlive the lexer and its tokens; name is the file's, for errors.
  VrmlLexer(std::string_view text, std::string_view name);

  const Token& peek() const { return next_; }
  Token take();
  std::size_t offset() const { return pos_; }
  std::string_view name() const { return name_; }

  /// Throws ParseError naming the file and the line.
  [[noreturn]] void fail(std::uint64_t line, const std::string& message) const;

 private:
  Token scan();
  Token string_token();

  std::string_view text_;
  std::string_view name_;
  std::size_t pos_ = 0;
  std::uint64_t line_ = 1;
  Token next_;
};

/// A token as an error message names it: "the end of the file", "a string", or the word quoted.
std::string describe(const Token& token);

}  // namespace countershade::detail
