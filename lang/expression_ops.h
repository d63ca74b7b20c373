#pragma once
// The operations of lang/expression.h's register program (detail::Instr::op), shared by its evaluators: the
// double evaluator in expression.cpp and the interval evaluator in interval.cpp. Internal to lang/.

#include <cstdint>

namespace mcv::lang::detail {

enum class Op : std::uint8_t {
  kConst, kVar, kStore,
  kNeg, kAdd, kSub, kMul, kDiv, kPow,
  kSin, kCos, kTan, kAsin, kAcos, kAtan, kAtan2, kExp, kLog, kSqrt, kAbs, kTanh, kSinh, kCosh,
  kMin, kMax, kClip, kSign, kHypot, kFloor,
  kLt, kLe, kGt, kGe, kEq, kNe, kAnd, kOr, kNot, kSelect,
  // Code generation only (never in trees): one operand is the immediate imm, or x**2 as x*x.
  kAddK, kSubK, kKSub, kMulK, kDivK, kKDiv, kPowK, kKPow, kSquare,
};

}  // namespace mcv::lang::detail
