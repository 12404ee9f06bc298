# SPDX-License-Identifier: MIT
# Entry points for people and CI. `make demo` and `make test` work on a fresh Debian 12
# machine: both install what is missing first (tools/install-deps, one list per purpose),
# then configure and build only what they need.
BUILD      ?= build
JOBS       ?= $(shell nproc)
GENERATOR  ?= Ninja
CMAKE_ARGS ?=
CTEST_ARGS ?=

.PHONY: all deps configure build test demo targets long bench sanitize sanitize-core fuzz release package format format-check tidy tidy-changed lint clean

all: build

# What `make test` needs: building, the tests, the benchmarks (compiled by `make test` so
# they cannot rot) and the package tools (the package test).
deps:
	@./tools/install-deps build test bench package

configure: deps
	@cmake -S . -B $(BUILD) -G $(GENERATOR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLINENAV_BUILD_TESTS=ON -DLINENAV_BUILD_BENCH=ON $(CMAKE_ARGS) >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

# Label "targets" marks tests of goals the code does not meet yet (see `make targets`);
# label "long" the real-time runs too long for the suite's 20 minutes (see `make long`).
test: build
	@ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS) -LE 'targets|long' $(CTEST_ARGS)

# Long real-time runs (the daemon repeating the corridor, about 5 minutes), one at a time.
long: build
	@ctest --test-dir $(BUILD) --output-on-failure -L long $(CTEST_ARGS)

# Teach, map and repeat in the simulated corridor (both turns) from an offset start; prints
# the figures and writes the top view. `--world room` runs the room. Installs only the build
# list and builds only the linenav tool and its libraries; a fresh tree is configured without
# tests and benchmarks (their packages are not installed), an existing one is left as it is.
demo:
	@./tools/install-deps build
	@cmake -S . -B $(BUILD) -G $(GENERATOR) -DCMAKE_BUILD_TYPE=RelWithDebInfo $(if $(wildcard $(BUILD)/CMakeCache.txt),,-DLINENAV_BUILD_TESTS=OFF -DLINENAV_BUILD_BENCH=OFF) $(CMAKE_ARGS) >/dev/null
	@cmake --build $(BUILD) -j $(JOBS) --target linenav
	@$(BUILD)/tools/linenav demo --world corridor

# Tests of goals not met yet: they print the measured figures and fail where a bound is missed.
# The generated-worlds table (tests/integration/generated_worlds_test.cpp) is printed last,
# whether its targets were met or not.
GENERATED_TABLE = $(BUILD)/targets/generated_worlds/table.txt
targets: build
	@rm -f $(GENERATED_TABLE)
	@ctest --test-dir $(BUILD) --output-on-failure -L targets $(CTEST_ARGS); rc=$$?; \
	  if [ -f $(GENERATED_TABLE) ]; then echo "== generated worlds (gen:1 .. gen:20)"; cat $(GENERATED_TABLE); fi; \
	  exit $$rc

# Google Benchmark binaries, each writing build/bench/<name>.json. Random interleaving
# runs the repetitions of competing benchmarks alternately, so a noisy neighbour hurts both.
bench: build
	@mkdir -p $(BUILD)/bench
	@set -e; for b in $(BUILD)/bench/bin/*; do \
	  name=$$(basename $$b); echo "== $$name"; \
	  $$b --benchmark_enable_random_interleaving=true --benchmark_out=$(BUILD)/bench/$$name.json --benchmark_out_format=json; \
	done

# ASan+UBSan over every test, TSan over the tests labelled "concurrency".
sanitize: deps
	@cmake -S . -B $(BUILD)-asan -G $(GENERATOR) -DCMAKE_BUILD_TYPE=Debug -DLINENAV_SANITIZE=address,undefined -DLINENAV_BUILD_BENCH=OFF >/dev/null
	@cmake --build $(BUILD)-asan -j $(JOBS)
	@ctest --test-dir $(BUILD)-asan --output-on-failure -j $(JOBS) -LE 'no-sanitize|targets|integration'
	@cmake -S . -B $(BUILD)-tsan -G $(GENERATOR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLINENAV_SANITIZE=thread -DLINENAV_BUILD_BENCH=OFF >/dev/null
	@cmake --build $(BUILD)-tsan -j $(JOBS)
	@ctest --test-dir $(BUILD)-tsan --output-on-failure -j $(JOBS) -L concurrency

# What CI runs: ASan+UBSan over core/, TSan over core/ and the multi-threaded runtime (the
# e-stop latch, the control server, the daemon's estop/release/restart paths, the robot
# driver's motion word). Only those test binaries are built there, so only their tests are
# discovered, to keep CI short.
SANITIZE_TSAN_TARGETS ?= core_tests core_concurrency_tests pipeline_runtime_concurrency_tests pioneer_motion_tests
sanitize-core: deps
	@cmake -S . -B $(BUILD)-asan -G $(GENERATOR) -DCMAKE_BUILD_TYPE=Debug -DLINENAV_SANITIZE=address,undefined -DLINENAV_BUILD_BENCH=OFF >/dev/null
	@cmake --build $(BUILD)-asan -j $(JOBS) --target core_tests core_concurrency_tests
	@ctest --test-dir $(BUILD)-asan --output-on-failure -j $(JOBS) -L 'core|concurrency' -LE no-sanitize -E '^pipeline\.runtime\.concurrency$$'
	@cmake -S . -B $(BUILD)-tsan -G $(GENERATOR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLINENAV_SANITIZE=thread -DLINENAV_BUILD_BENCH=OFF >/dev/null
	@cmake --build $(BUILD)-tsan -j $(JOBS) --target $(SANITIZE_TSAN_TARGETS)
	@ctest --test-dir $(BUILD)-tsan --output-on-failure -j $(JOBS) -L concurrency

# A Release build of the libraries and tools (no tests), installing to /usr: what a user
# after speed or a packager builds, and what CI checks with warnings as errors
# (CMAKE_ARGS=-DLINENAV_WERROR=ON). Same settings as the `release` preset.
RELEASE ?= $(BUILD)-release
release:
	@./tools/install-deps build
	@cmake -S . -B $(RELEASE) -G $(GENERATOR) -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/usr -DLINENAV_BUILD_TESTS=OFF -DLINENAV_BUILD_BENCH=OFF $(CMAKE_ARGS) >/dev/null
	@cmake --build $(RELEASE) -j $(JOBS)

# The Debian package of the Release build: $(RELEASE)/linenav_<version>_<arch>.deb
# (`dpkg -c` lists it, `apt install ./linenav_*.deb` installs it).
package: release
	@./tools/install-deps package
	@cd $(RELEASE) && cpack -G DEB

# libFuzzer on the ARCOS decoder for a bounded time, in its own clang build tree. New
# inputs go to $(BUILD)-fuzz/corpus; the checked-in seeds (tests/fuzz/corpus/decoder) are
# only read. Copy a crash or a new interesting input there to keep it as a regression test.
FUZZ_SECONDS ?= 60
fuzz:
	@./tools/install-deps build test fuzz
	@cmake -S . -B $(BUILD)-fuzz -G $(GENERATOR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DLINENAV_FUZZ=ON -DLINENAV_BUILD_BENCH=OFF >/dev/null
	@cmake --build $(BUILD)-fuzz -j $(JOBS) --target fuzz_arcos_decoder
	@mkdir -p $(BUILD)-fuzz/corpus
	@$(BUILD)-fuzz/tests/fuzz/fuzz_arcos_decoder -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 $(BUILD)-fuzz/corpus tests/fuzz/corpus/decoder

format:
	@git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

# clang-format --dry-run -Werror on the lines changed since the merge base with main
# (.ci/format-check; FORMAT_ALL=1 checks every file whole, FORMAT_BASE=REV another base).
format-check:
	@./tools/install-deps lint
	@./.ci/format-check

# clang-tidy (.clang-tidy) over the libraries' sources, in parallel, on the compile commands
# of $(BUILD). TIDY_FILES narrows it (a regex on paths).
TIDY_FILES ?= ^$(CURDIR)/(core|control|drivers|pipeline)/.*\.cpp$$
tidy: configure
	@./tools/install-deps lint
	@run-clang-tidy -quiet -p $(BUILD) -j $(JOBS) '$(TIDY_FILES)' > $(BUILD)/clang-tidy.log 2>&1 \
	  || { grep -E 'error:|warning:' $(BUILD)/clang-tidy.log | sort -u; echo "clang-tidy: see $(BUILD)/clang-tidy.log"; exit 1; }
	@echo "clang-tidy: no findings in the libraries"

# The same over the library sources changed since the merge base with main (what CI runs).
tidy-changed: configure
	@./tools/install-deps lint
	@./.ci/tidy-changed $(BUILD) $(JOBS)

lint: format-check tidy-changed

clean:
	rm -rf $(BUILD) $(BUILD)-asan $(BUILD)-tsan $(BUILD)-fuzz $(RELEASE)
