# hairlod: the two commands of the quick start are `make run` and `make test`.
BUILD ?= build
ASAN_BUILD ?= build-asan
JOBS ?= $(shell nproc)
SCENE ?=
OUT ?= out/default
# the quick start renders at 640x360 (llvmpipe on two cores); SIZE=1280x720 for the full size
SIZE ?= 640x360

.PHONY: all bootstrap build run test test-asan bench clean format

all: build

bootstrap:
	@scripts/bootstrap

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

build: bootstrap $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j$(JOBS)

# the main job on the built-in default scene (the paper's benchmark head): simulate and
# render 240 frames to $(OUT)/frames/*.png, $(OUT)/default.mp4 and $(OUT)/stats.json
run: build
	$(BUILD)/bin/hairlod run $(SCENE) --size $(SIZE) --out $(OUT)

# the whole suite: Release tests, then the core tests under ASan + UBSan
test: build test-asan
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

$(ASAN_BUILD)/CMakeCache.txt:
	cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHAIRLOD_SANITIZE=ON \
	  -DHAIRLOD_CORE_ONLY=ON -DHAIRLOD_BUILD_BENCH=OFF

test-asan: bootstrap $(ASAN_BUILD)/CMakeCache.txt
	cmake --build $(ASAN_BUILD) -j$(JOBS)
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --output-on-failure -j$(JOBS)

bench: build
	$(BUILD)/bin/bench_dynamics
	$(BUILD)/bin/bench_lod
	$(BUILD)/bin/bench_collide
	$(BUILD)/bin/bench_render

format:
	clang-format -i $$(git ls-files '*.cpp' '*.h')

clean:
	rm -rf $(BUILD) $(ASAN_BUILD)
