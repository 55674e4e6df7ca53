# The two commands of the README: `make run` and `make test`. Plain `make` builds build/centridem.
BUILD ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
CASE ?= examples/quick.toml
OUT ?= runs/quick

.PHONY: all deps configure build run test bench clean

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

bench: build
	$(BUILD)/bench_kernels

clean:
	rm -rf $(BUILD)
