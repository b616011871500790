# The two commands a newcomer needs (README): `make demo` and `make test`.
# Both install what is missing (scripts/install-deps), then build only what they run:
# `make demo` the tmls executable, `make test` the test executables and tmls (no
# benchmark), twice: a Release tree, then a tree under AddressSanitizer + UBSan.
BUILD      ?= build
ASAN_BUILD ?= build-asan
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 300
JOBS       ?= $(shell nproc)
DEMO_OUT   ?= demo-out

# The sanitizer tree: -O1 (the optimisation AddressSanitizer recommends: fast enough
# to run, much quicker to compile than -O2) and line tables only (-g1), which is all a
# sanitizer's stack trace needs; the checks themselves are the same at any level.
ASAN_FLAGS ?= -O1 -g1 -DNDEBUG

.PHONY: all deps build build-tests test test-release test-asan fuzz fuzz-build test-fuzz demo bench clean

all: build

deps:
	@bash scripts/install-deps

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

# Everything, benchmarks included.
build: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS)

build-tests: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS) --target tmls_tests

# Release suite, then the same unit suites under AddressSanitizer + UBSan.
test: test-release
	$(MAKE) --no-print-directory test-asan
	$(MAKE) --no-print-directory test-fuzz

test-release: build-tests
	bash scripts/test-npm-deps
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

test-asan: deps
	cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$(ASAN_FLAGS)" -DTMLS_SANITIZE=ON -DTMLS_BUILD_BENCH=OFF
	cmake --build $(ASAN_BUILD) -j $(JOBS) --target tmls_tests
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --output-on-failure -j $(JOBS) -E 'Slow|Browser'

# libFuzzer harnesses (fuzz/, clang, ASan + UBSan): `make fuzz` runs each for
# FUZZ_SECONDS, `make test` for 20 s; each prints executions and edges covered.
fuzz-build: deps
	cmake -S . -B $(FUZZ_BUILD) -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTMLS_FUZZ=ON \
	  -DTMLS_BUILD_BENCH=OFF
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target tmls_fuzzers

fuzz: fuzz-build
	bash fuzz/run.sh $(FUZZ_BUILD)/bin $(FUZZ_SECONDS)

test-fuzz: fuzz-build
	bash fuzz/run.sh $(FUZZ_BUILD)/bin 20

demo: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS) --target tmls
	$(BUILD)/bin/tmls demo --out $(DEMO_OUT)

bench: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS) --target tmls_benches
	bash bench/run-all

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(FUZZ_BUILD)
