// Fuzzer of the design language: lexer, parser, checker (compile) and evaluator (run, call) on arbitrary text.
// The builtins are the small registry of tests/lang/fuzz_fixture.h (shared with the fuzz test); the step limit is
// small so that every input is cheap.

#include "fuzz/fuzz_util.h"
#include "lang/evaluator.h"
#include "tests/lang/fuzz_fixture.h"

namespace {

using namespace mcv::lang;

using fuzz_fixture::measurements;
using fuzz_fixture::registry;

void call_all(const Program& p, const Environment& env, const Limits& limits) {
  for (const auto& fn : p.functions()) {
    for (int variant = 0; variant < 2; ++variant) {
      try {
        if (variant == 0) {
          call(p, env, fn, {measurements()});
        } else {
          call(p, env, fn, {Value::number(0.5)}, {{"x", Value::vector(Eigen::VectorXd::Ones(3))}});
        }
      } catch (const mcv::Error&) {
      }
    }
    if (const Value* f = env.find(fn)) {
      try {
        call_value(*f, env, {measurements()}, {}, limits);
      } catch (const mcv::Error&) {
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Builtins builtins = registry();
  CompileOptions opts;
  opts.limits.max_steps = 20000;
  opts.globals = {"external"};
  try {
    const Program p = compile(mcv::fuzz::text_of(data, size), "fuzz", builtins, opts);
    Environment env;
    env.globals["external"] = Value::number(1.0);
    env = run(p, env);
    (void)p.top_level_names();
    call_all(p, env, opts.limits);
  } catch (const LangError& e) {
    if (e.line() < 1 || e.column() < 1 || e.step() != "fuzz") std::abort();  // every LangError has a location
  } catch (const mcv::Error&) {
  }
  return 0;
}
