#pragma once
// Parser of the design language: tokens (lexer.h) to the AST (ast.h).
//
// Grammar (a subset of Python 3; precedence from loosest to tightest):
//   expr     := or ['if' or 'else' expr]        or := and ('or' and)*       and := not ('and' not)*
//   not      := 'not' not | cmp                 cmp := arith (('<'|'<='|'>'|'>='|'=='|'!=') arith)*
//   arith    := term (('+'|'-') term)*          term := factor (('*'|'/'|'//'|'%'|'@') factor)*
//   factor   := ('-'|'+') factor | power        power := primary ['**' factor]      (right-associative)
//   primary  := atom ('(' args ')' | '[' subscripts ']' | '.' NAME)*
//   atom     := NAME | NUMBER | STRING+ | True | False | None | '(' [exprs] ')' | '[' [exprs] ']' | '{' [dict] '}'
// Statements: `target = expr` (targets: name, subscript, or names separated by commas), `target op= expr`,
// `def name(params):`, `if/elif/else`, `for name in range(literal[, literal[, literal]]):`, `return [expr]`,
// `import numpy as np`, `import math`, `pass`, docstrings, and `xs.append(v)` on a name (read as xs += [v]);
// op= is + - * / // % ** @; def parameters may have defaults and annotations (ignored). Anything else of Python (while, lambda, class, global,
// try, with, del, from-import, ...) is rejected with a message saying what to write instead; the *checker* decides
// which imports are accepted. Nesting is bounded (kMaxNesting) so hostile input cannot exhaust the stack.
//
// Throws LangError naming `step`, line, column, what was expected and what was found.

#include <string>

#include "lang/ast.h"

namespace mcv::lang {

inline constexpr int kMaxNesting = 64;
// Bound on the depth of an expression tree (a chain a + b + c + ... is as deep as it is long), so that every
// recursive pass over it (checker, evaluator, printer, destructor) has bounded stack use.
inline constexpr int kMaxExprDepthModule = 200;
inline constexpr int kMaxExprDepthStandalone = 1000;

// Parses a single expression occupying the whole text (newlines are whitespace).
ExprPtr parse_expression(const std::string& text, const std::string& step, int max_depth = kMaxExprDepthStandalone);

// Parses a design block.
Module parse_module(const std::string& source, const std::string& step, int max_depth = kMaxExprDepthModule);

}  // namespace mcv::lang
