#include "lang/lexer.h"

#include <cctype>
#include <cstdlib>

#include "lang/lang_error.h"

namespace mcv::lang {
namespace {

bool is_name_start(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool is_name_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }

std::string show_char(char c) {
  if (c == '\n') return "end of line";
  if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) >= 127) {
    static const char* hex = "0123456789abcdef";
    std::string s = "character \\x";
    s += hex[(static_cast<unsigned char>(c) >> 4) & 15];
    s += hex[static_cast<unsigned char>(c) & 15];
    return s;
  }
  return std::string("\"") + c + "\"";
}

class Lexer {
 public:
  Lexer(const std::string& src, LexMode mode, const std::string& step) : s_(src), mode_(mode), step_(step) {}

  std::vector<Token> run() {
    indents_.push_back(0);
    at_line_start_ = mode_ == LexMode::kModule;
    while (true) {
      if (at_line_start_ && depth_ == 0) {
        if (!handle_indentation()) break;
        continue;
      }
      skip_spaces();
      if (i_ >= s_.size()) break;
      const char c = s_[i_];
      if (c == '#') {
        while (i_ < s_.size() && s_[i_] != '\n') advance();
        continue;
      }
      if (c == '\\' && i_ + 1 < s_.size() && (s_[i_ + 1] == '\n' || (s_[i_ + 1] == '\r' && i_ + 2 < s_.size() &&
                                                                       s_[i_ + 2] == '\n'))) {
        advance();
        if (s_[i_] == '\r') advance();
        advance();  // the newline: continuation
        continue;
      }
      if (c == '\n') {
        if (mode_ == LexMode::kModule && depth_ == 0) {
          if (!out_.empty() && out_.back().kind != Tok::kNewline) push(Tok::kNewline, "", line_, col_);
          advance();
          at_line_start_ = true;
        } else {
          advance();
        }
        continue;
      }
      if (c == '\r') {
        advance();
        continue;
      }
      if (is_name_start(c)) {
        lex_name();
      } else if (is_digit(c) || (c == '.' && i_ + 1 < s_.size() && is_digit(s_[i_ + 1]))) {
        lex_number();
      } else if (c == '"' || c == '\'') {
        lex_string();
      } else {
        lex_op();
      }
    }
    if (depth_ > 0) {
      const Token& open = brackets_.back();
      fail(open.line, open.column, "a closing bracket for this \"" + open.text + "\"", "end of text");
    }
    if (mode_ == LexMode::kModule) {
      if (!out_.empty() && out_.back().kind != Tok::kNewline) push(Tok::kNewline, "", line_, col_);
      while (indents_.size() > 1) {
        indents_.pop_back();
        push(Tok::kDedent, "", line_, col_);
      }
    }
    push(Tok::kEnd, "", line_, col_);
    return std::move(out_);
  }

 private:
  [[noreturn]] void fail(int line, int col, const std::string& expected, const std::string& found) const {
    throw LangError(step_, line, col, expected, found);
  }

  void advance() {
    if (s_[i_] == '\n') {
      ++line_;
      col_ = 1;
    } else {
      ++col_;
    }
    ++i_;
  }

  void skip_spaces() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\f')) advance();
  }

  void push(Tok kind, std::string text, int line, int col, double number = 0.0) {
    Token t;
    t.kind = kind;
    t.text = std::move(text);
    t.number = number;
    t.line = line;
    t.column = col;
    out_.push_back(std::move(t));
  }

  // At the start of a physical line outside brackets: measures indentation, emits INDENT/DEDENT for non-blank
  // lines. Returns false at the end of the text.
  bool handle_indentation() {
    int width = 0;
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\f')) {
      width = s_[i_] == '\t' ? (width / 8 + 1) * 8 : width + 1;
      advance();
    }
    if (i_ >= s_.size()) return false;
    const char c = s_[i_];
    if (c == '\n' || c == '#' || c == '\r') {  // blank or comment-only line
      while (i_ < s_.size() && s_[i_] != '\n') advance();
      if (i_ < s_.size()) advance();
      return true;
    }
    at_line_start_ = false;
    if (width > indents_.back()) {
      if (out_.empty()) fail(line_, col_, "no indentation on the first statement", "indentation");
      indents_.push_back(width);
      push(Tok::kIndent, "", line_, col_);
    } else {
      while (width < indents_.back()) {
        indents_.pop_back();
        push(Tok::kDedent, "", line_, col_);
      }
      if (width != indents_.back())
        fail(line_, col_, "an indentation of " + std::to_string(indents_.back()) +
                              " spaces matching an enclosing block", "an indentation of " + std::to_string(width));
    }
    return true;
  }

  void lex_name() {
    const int l = line_, c = col_;
    const std::size_t start = i_;
    while (i_ < s_.size() && is_name_char(s_[i_])) advance();
    push(Tok::kName, s_.substr(start, i_ - start), l, c);
  }

  void lex_number() {
    const int l = line_, c = col_;
    std::string digits;
    auto take_digits = [&] {
      bool any = false;
      while (i_ < s_.size() && (is_digit(s_[i_]) || (s_[i_] == '_' && any))) {
        if (s_[i_] != '_') digits += s_[i_];
        any = true;
        advance();
      }
      return any;
    };
    take_digits();
    if (i_ < s_.size() && s_[i_] == '.') {
      digits += '.';
      advance();
      take_digits();
    }
    if (i_ < s_.size() && (s_[i_] == 'e' || s_[i_] == 'E')) {
      digits += 'e';
      advance();
      if (i_ < s_.size() && (s_[i_] == '+' || s_[i_] == '-')) {
        digits += s_[i_];
        advance();
      }
      if (!take_digits()) fail(line_, col_, "digits of the exponent", i_ < s_.size() ? show_char(s_[i_]) : "end of text");
    }
    if (i_ < s_.size() && is_name_char(s_[i_]))
      fail(line_, col_, "an operator or delimiter after the number", show_char(s_[i_]));
    const double v = std::strtod(digits.c_str(), nullptr);
    push(Tok::kNumber, digits, l, c, v);
  }

  void lex_string() {
    const int l = line_, c = col_;
    const char q = s_[i_];
    const bool triple = i_ + 2 < s_.size() && s_[i_ + 1] == q && s_[i_ + 2] == q;
    for (int k = 0; k < (triple ? 3 : 1); ++k) advance();
    std::string value;
    while (true) {
      if (i_ >= s_.size()) fail(l, c, std::string("the closing ") + (triple ? std::string(3, q) : std::string(1, q)) +
                                         " of this string", "end of text");
      const char ch = s_[i_];
      if (!triple && ch == '\n') fail(l, c, std::string("the closing ") + q + " of this string", "end of line");
      if (ch == q && (!triple || (i_ + 2 < s_.size() && s_[i_ + 1] == q && s_[i_ + 2] == q))) {
        for (int k = 0; k < (triple ? 3 : 1); ++k) advance();
        break;
      }
      if (ch == '\\' && i_ + 1 < s_.size()) {
        advance();
        const char e = s_[i_];
        switch (e) {
          case 'n': value += '\n'; break;
          case 't': value += '\t'; break;
          case 'r': value += '\r'; break;
          case '0': value += '\0'; break;
          case '\\': value += '\\'; break;
          case '\'': value += '\''; break;
          case '"': value += '"'; break;
          case '\n': break;  // escaped newline: continuation inside the string
          default: value += '\\'; value += e; break;
        }
        advance();
        continue;
      }
      value += ch;
      advance();
    }
    push(Tok::kString, std::move(value), l, c);
  }

  void lex_op() {
    static const char* const kThree[] = {"**=", "//=", "...", nullptr};
    static const char* const kTwo[] = {"**", "//", "==", "!=", "<=", ">=", "+=", "-=", "*=", "/=", "%=", "@=",
                                       "->", "<<", ">>", nullptr};
    static const std::string kOne = "()[]{},:.;+-*/%@=<>~&|^!";
    const int l = line_, c = col_;
    std::string op;
    for (const char* const* p = kThree; *p && op.empty(); ++p)
      if (s_.compare(i_, 3, *p) == 0) op = *p;
    for (const char* const* p = kTwo; *p && op.empty(); ++p)
      if (s_.compare(i_, 2, *p) == 0) op = *p;
    if (op.empty() && kOne.find(s_[i_]) != std::string::npos) op = std::string(1, s_[i_]);
    if (op.empty()) fail(l, c, "a name, number, string, operator or delimiter", show_char(s_[i_]));
    for (std::size_t k = 0; k < op.size(); ++k) advance();
    if (op == "(" || op == "[" || op == "{") {
      ++depth_;
      Token t;
      t.text = op;
      t.line = l;
      t.column = c;
      brackets_.push_back(t);
    } else if (op == ")" || op == "]" || op == "}") {
      const char want = op == ")" ? '(' : op == "]" ? '[' : '{';
      if (depth_ == 0) fail(l, c, "no closing bracket without an opening one", "\"" + op + "\"");
      if (brackets_.back().text[0] != want) {
        const char close = brackets_.back().text[0] == '(' ? ')' : brackets_.back().text[0] == '[' ? ']' : '}';
        fail(l, c, std::string("\"") + close + "\" closing the \"" + brackets_.back().text + "\" of line " +
                       std::to_string(brackets_.back().line) + ", column " + std::to_string(brackets_.back().column),
             "\"" + op + "\"");
      }
      --depth_;
      brackets_.pop_back();
    }
    push(Tok::kOp, op, l, c);
  }

  const std::string& s_;
  LexMode mode_;
  const std::string& step_;
  std::size_t i_ = 0;
  int line_ = 1;
  int col_ = 1;
  int depth_ = 0;
  bool at_line_start_ = false;
  std::vector<int> indents_;
  std::vector<Token> brackets_;
  std::vector<Token> out_;
};

}  // namespace

std::vector<Token> tokenize(const std::string& source, LexMode mode, const std::string& step) {
  return Lexer(source, mode, step).run();
}

std::string describe(const Token& t) {
  switch (t.kind) {
    case Tok::kName: return "\"" + t.text + "\"";
    case Tok::kNumber: return "number " + t.text;
    case Tok::kString: {
      std::string s = t.text.size() > 20 ? t.text.substr(0, 20) + "..." : t.text;
      return "string \"" + s + "\"";
    }
    case Tok::kOp: return "\"" + t.text + "\"";
    case Tok::kNewline: return "end of line";
    case Tok::kIndent: return "indentation";
    case Tok::kDedent: return "end of block";
    case Tok::kEnd: return "end of text";
  }
  return "token";
}

}  // namespace mcv::lang
