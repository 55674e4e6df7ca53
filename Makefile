# The two commands of the README: `make run` and `make test`. Plain `make` builds build/centridem.
BUILD ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
CASE ?= examples/quick.toml
OUT ?= runs/quick

# The hardening half of `make test`: the whole suite again under AddressSanitizer and
# UndefinedBehaviorSanitizer (clang), then FUZZ_SECONDS of libFuzzer on the case parser.
SANITIZE_BUILD ?= build-sanitize
FUZZ_SECONDS ?= 60

.PHONY: all deps configure build run test sanitize fuzz bench clean

all: build

deps:
	@bash tools/install-deps.sh

$(BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

configure: deps $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j $(JOBS)

run: build
	$(BUILD)/centridem run $(CASE) --out $(OUT) --force

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)
	$(MAKE) sanitize fuzz

$(SANITIZE_BUILD)/CMakeCache.txt: | deps
	CC=clang CXX=clang++ cmake -S . -B $(SANITIZE_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DCENTRIDEM_SANITIZE=ON -DCENTRIDEM_FUZZ=ON -DCENTRIDEM_BUILD_BENCH=OFF

sanitize: $(SANITIZE_BUILD)/CMakeCache.txt
	cmake --build $(SANITIZE_BUILD) -j $(JOBS)
	cd $(SANITIZE_BUILD) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest --output-on-failure -j $(JOBS)

fuzz: $(SANITIZE_BUILD)/CMakeCache.txt
	cmake --build $(SANITIZE_BUILD) -j $(JOBS) --target fuzz_case
	bash tools/fuzz.sh $(SANITIZE_BUILD) $(FUZZ_SECONDS)

bench: build
	$(BUILD)/bench_kernels

clean:
	rm -rf $(BUILD) $(SANITIZE_BUILD)
