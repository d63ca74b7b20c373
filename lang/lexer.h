#pragma once
// Lexer of the design language (a small, pure subset of Python).
//
// Two modes:
//  - kModule: Python layout rules. Logical lines end in kNewline; a deeper indentation opens a block (kIndent),
//    a shallower one closes blocks (kDedent, one per closed level). Newlines inside (), [] and {} and after a
//    trailing backslash continue the logical line. Blank and comment-only lines produce nothing. Tabs in
//    indentation advance to the next multiple of 8, as in Python.
//  - kExpression: a single expression (verification specs); every newline is whitespace, no layout tokens.
// Comments run from '#' to the end of the line. Strings: '...', "...", and triple-quoted forms (which may span
// lines), with the escapes \n \t \\ \' \" \r \0. Numbers: 12, 1.5, .5, 1., 1e-3, 1_000 (float64 always).
// Lines and columns are 1-based; a tab counts as one column.
//
// Throws LangError (step, line, column, expected, found) on an unknown character, an unterminated string, a
// malformed number, an inconsistent dedent or an unbalanced closing bracket.

#include <string>
#include <vector>

namespace mcv::lang {

enum class Tok {
  kName,     // identifiers and keywords (keywords are names the parser recognises)
  kNumber,   // numeric literal; Token::number holds its value
  kString,   // string literal; Token::text holds the decoded value
  kOp,       // operator or delimiter; Token::text holds it, e.g. "**", "<=", "("
  kNewline,  // end of a logical line (module mode only)
  kIndent,   // block opened (module mode only)
  kDedent,   // block closed (module mode only)
  kEnd,      // end of the text
};

struct Token {
  Tok kind = Tok::kEnd;
  std::string text;
  double number = 0.0;
  int line = 1;
  int column = 1;
};

enum class LexMode { kModule, kExpression };

// Tokenizes `source`; `step` names the design block in errors. The result always ends with kEnd (in module mode
// preceded by a kNewline for a non-empty last line and by kDedent tokens closing every open block).
std::vector<Token> tokenize(const std::string& source, LexMode mode, const std::string& step);

// How a token reads in an error message: `"x4"`, `number 3`, `string "abc"`, `"**"`, `end of line`,
// `end of text`, `indentation`.
std::string describe(const Token& t);

}  // namespace mcv::lang
