// Fuzzer of the expression engine (lang/expression.h, lang/interval.h) that specs' dynamics, controllers and
// safety indices go through: parse over three variables, evaluate, differentiate, print and re-parse (the
// printed text must parse and print the same again), and the interval enclosure over a box, which must
// contain the value at a point of the box.

#include <cmath>

#include "fuzz/fuzz_util.h"
#include "lang/expression.h"
#include "lang/interval.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using mcv::lang::Expression;
  static const std::vector<std::string> kVars = {"x1", "x2", "u0"};
  try {
    const Expression e = Expression::parse(mcv::fuzz::text_of(data, size), kVars, "fuzz");
    const double at[3] = {0.5, -1.25, 2.0};
    const std::string text = e.to_string();
    const Expression again = Expression::parse(text, kVars, "fuzz (printed)");
    if (again.to_string() != text) std::abort();  // printing is a fixed point
    for (std::size_t v = 0; v < kVars.size(); ++v) {
      const Expression d = e.derivative(v);
      (void)d.eval(at);
    }
    (void)e.depends_on(0);
    // Soundness of the enclosure (lang/interval.h): a non-NaN value at a point of the box lies inside it.
    using mcv::lang::Interval;
    const Interval box[3] = {{0.25, 0.75}, {-1.5, -1.0}, {2.0, 2.0}};
    const Interval enc = mcv::lang::eval_interval(e, box);
    const double v = e.eval(at);
    if (!std::isnan(v) && !enc.contains(v)) std::abort();
  } catch (const mcv::Error&) {
  }
  return 0;
}
