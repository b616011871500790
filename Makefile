# The two commands a newcomer needs (README): `make demo` and `make test`.
# Both install what is missing (scripts/install-deps), then build only what they run:
# `make demo` the tmls executable, `make test` the test executables and tmls (no
# benchmark) twice: a Release tree, then one tree under AddressSanitizer + UBSan
# (clang) that also holds the libFuzzer harnesses.
BUILD      ?= build
ASAN_BUILD ?= build-asan
FUZZ_SECONDS ?= 300
JOBS       ?= $(shell nproc)
DEMO_OUT   ?= demo-out
# Ninja starts a library's compilations before the libraries it links are archived,
# which keeps both cores busy through a fresh build. A tree made earlier keeps the
# generator it was made with (cmake refuses to change it).
GENERATOR  ?= Ninja
generator   = $(if $(wildcard $(1)/CMakeCache.txt),,-G "$(GENERATOR)")

# The sanitizer tree: -O1 (the optimisation AddressSanitizer recommends: fast enough
# to run, much quicker to compile than -O2) and line tables only (-g1), which is all a
# sanitizer's stack trace needs; the checks themselves are the same at any level.
ASAN_FLAGS ?= -O1 -g1 -DNDEBUG

.PHONY: all deps build build-tests test test-release test-asan build-asan fuzz test-fuzz demo bench clean

all: build

deps:
	@bash scripts/install-deps

$(BUILD)/CMakeCache.txt:
	cmake $(call generator,$(BUILD)) -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

# Everything, benchmarks included.
build: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS)

build-tests: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS) --target tmls_tests

# Release suite, then the unit, command-line and fuzz suites under AddressSanitizer +
# UBSan (each libFuzzer harness for 10 s).
test: test-release
	$(MAKE) --no-print-directory test-asan

test-release: build-tests
	bash scripts/test-npm-deps
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

build-asan: deps
	cmake $(call generator,$(ASAN_BUILD)) -S . -B $(ASAN_BUILD) -DCMAKE_CXX_COMPILER=clang++ \
	  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$(ASAN_FLAGS)" \
	  -DTMLS_SANITIZE=ON -DTMLS_FUZZ=ON -DTMLS_BUILD_BENCH=OFF
	cmake --build $(ASAN_BUILD) -j $(JOBS) --target tmls_tests tmls_fuzzers

test-asan: build-asan
	bash scripts/test-npm-deps
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --output-on-failure -j $(JOBS) -E 'Slow|Browser'

# libFuzzer harnesses (fuzz/; the sanitizer tree): `make fuzz` runs each for
# FUZZ_SECONDS, `make test` for 10 s; each prints executions and edges covered.
fuzz: build-asan
	bash fuzz/run.sh $(ASAN_BUILD)/bin $(FUZZ_SECONDS)

test-fuzz: build-asan
	cd $(ASAN_BUILD) && ctest --output-on-failure -j $(JOBS) -L fuzz

demo: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS) --target tmls
	$(BUILD)/bin/tmls demo --out $(DEMO_OUT)

bench: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS) --target tmls_benches
	bash bench/run-all

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) build-fuzz
