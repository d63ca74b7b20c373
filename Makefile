# Thin wrapper over CMake. `make demo` and `make test` are the two set-up commands.
BUILD ?= build
JOBS  ?= 2
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release

.PHONY: deps configure build test demo bench fuzz sanitize sanitize-asan sanitize-tsan sanitize-ci clean

deps:
	@bash scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD) $(CMAKE_FLAGS) >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

test: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 900

demo: build
	@bash scripts/demo.sh $(BUILD)

bench: deps
	@cmake -S . -B $(BUILD) $(CMAKE_FLAGS) -DMCVERIFY_BUILD_BENCHMARKS=ON >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)
	@bash benchmarks/run.sh $(BUILD)

# libFuzzer targets (fuzz/), built with clang into their own folder and run FUZZ_RUNS executions each
# (fuzz/run.sh: per-input timeout, leak detection; findings fail the target).
FUZZ_BUILD ?= build-fuzz
FUZZ_RUNS  ?= 100000
fuzz: deps
	@cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
	       -DMCVERIFY_FUZZ=ON $(FUZZ_CMAKE_FLAGS) >/dev/null
	@cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzzers
	@bash fuzz/run.sh $(FUZZ_BUILD) $(FUZZ_RUNS)

# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer, and the multithreaded tests under
# ThreadSanitizer, each in its own build folder (scripts/sanitize.sh: options and why).
sanitize: sanitize-asan sanitize-tsan

sanitize-asan: deps
	@bash scripts/sanitize.sh asan

sanitize-tsan: deps
	@bash scripts/sanitize.sh tsan

# The part of `make sanitize` that fits in .ci/run after `make test` (measured: benchmarks/RESULTS.md).
sanitize-ci: deps
	@bash scripts/sanitize.sh ci

clean:
	@rm -rf $(BUILD)
