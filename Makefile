# Entry points for people and CI. `make demo` and `make test` work on a fresh Debian 12
# machine: both install what is missing first (tools/install-deps), then configure and build.
BUILD      ?= build
JOBS       ?= $(shell nproc)
GENERATOR  ?= Ninja
CMAKE_ARGS ?=
CTEST_ARGS ?=

.PHONY: all deps configure build test demo targets bench sanitize sanitize-core fuzz format clean

all: build

deps:
	@./tools/install-deps

configure: deps
	@cmake -S . -B $(BUILD) -G $(GENERATOR) -DCMAKE_BUILD_TYPE=RelWithDebInfo $(CMAKE_ARGS) >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

# Label "targets" marks tests of goals the code does not meet yet (see `make targets`).
test: build
	@ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS) -LE targets $(CTEST_ARGS)

# Teach, map and repeat in the simulated corridor (both turns) from an offset start; prints
# the figures and writes the top view. `--world room` runs the room.
demo: build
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

# What CI runs: the same, for core/ only (only core's test binaries are built there, so
# only their tests are discovered), to keep CI short.
sanitize-core: deps
	@cmake -S . -B $(BUILD)-asan -G $(GENERATOR) -DCMAKE_BUILD_TYPE=Debug -DLINENAV_SANITIZE=address,undefined -DLINENAV_BUILD_BENCH=OFF >/dev/null
	@cmake --build $(BUILD)-asan -j $(JOBS) --target core_tests core_concurrency_tests
	@ctest --test-dir $(BUILD)-asan --output-on-failure -j $(JOBS) -L 'core|concurrency' -LE no-sanitize
	@cmake -S . -B $(BUILD)-tsan -G $(GENERATOR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLINENAV_SANITIZE=thread -DLINENAV_BUILD_BENCH=OFF >/dev/null
	@cmake --build $(BUILD)-tsan -j $(JOBS) --target core_tests core_concurrency_tests
	@ctest --test-dir $(BUILD)-tsan --output-on-failure -j $(JOBS) -L concurrency

# libFuzzer on the ARCOS decoder for a bounded time, in its own clang build tree. New
# inputs go to $(BUILD)-fuzz/corpus; the checked-in seeds (tests/fuzz/corpus/decoder) are
# only read. Copy a crash or a new interesting input there to keep it as a regression test.
FUZZ_SECONDS ?= 60
fuzz: deps
	@cmake -S . -B $(BUILD)-fuzz -G $(GENERATOR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DLINENAV_FUZZ=ON -DLINENAV_BUILD_BENCH=OFF >/dev/null
	@cmake --build $(BUILD)-fuzz -j $(JOBS) --target fuzz_arcos_decoder
	@mkdir -p $(BUILD)-fuzz/corpus
	@$(BUILD)-fuzz/tests/fuzz/fuzz_arcos_decoder -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 $(BUILD)-fuzz/corpus tests/fuzz/corpus/decoder

format:
	@git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

clean:
	rm -rf $(BUILD) $(BUILD)-asan $(BUILD)-tsan $(BUILD)-fuzz
