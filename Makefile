# RSV — top-level entry points. `make` builds build/rsv; `make demo` runs the main job on a
# simulated sample; `make test` runs the whole suite, also under ASan + UBSan.
# Every target first installs missing Debian packages (scripts/install-deps.sh).

BUILD      ?= build
ASAN_BUILD ?= build-asan
TSAN_BUILD ?= build-tsan
JOBS       ?= $(shell nproc 2>/dev/null || echo 2)
DEMO_DIR   ?= demo

.PHONY: all deps e2e-deps build install demo test test-release test-asan test-tsan fuzz clean

all: build

deps:
	@./scripts/install-deps.sh

# playwright-core for the viewer's end-to-end test (from the npm registry; drives Debian's Chromium)
e2e-deps: deps
	@[ -d tests/e2e/node_modules/playwright-core ] || npm install --prefix tests/e2e --no-audit --no-fund --loglevel=error

build: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

# make install [PREFIX=/usr/local]: the rsv tool, librsv, rsv.h and the Python package (where
# /usr/bin/python3 finds it under PREFIX: lib/python3.X/dist-packages); DESTDIR=... stages it.
PREFIX ?= /usr/local
install: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=$(PREFIX) >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)
	@cmake --install $(BUILD)

demo: build
	@./scripts/demo.sh $(BUILD)/rsv $(DEMO_DIR)

test: test-release test-asan test-tsan

test-release: build e2e-deps
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

test-asan: e2e-deps
	@cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=Debug -DRSV_SANITIZE=ON >/dev/null
	@cmake --build $(ASAN_BUILD) -j $(JOBS)
	@cd $(ASAN_BUILD) && ctest --output-on-failure -j $(JOBS)

# ThreadSanitizer (clang + LLVM's libomp): the renderer's tile threads, progressive rendering
# and cancellation, the server's request and session threads, two GPU renderers of a field.
TSAN_TESTS = test_render|test_ray_lists|test_server|test_server_abuse|test_field|test_gpu_mock|test_internal
test-tsan: deps
	@cmake -S . -B $(TSAN_BUILD) -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRSV_TSAN=ON >/dev/null
	@cmake --build $(TSAN_BUILD) -j $(JOBS) --target rsv test_render test_ray_lists test_server test_field test_gpu_mock test_internal
	@cd $(TSAN_BUILD) && ctest --output-on-failure -j $(JOBS) -R '^($(TSAN_TESTS))$$'

# libFuzzer runs (clang): scripts/fuzz.sh [-t SECONDS] [TARGET...]; FUZZ_SECONDS each (600)
FUZZ_SECONDS ?= 600
fuzz: deps
	@./scripts/fuzz.sh -t $(FUZZ_SECONDS)

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(TSAN_BUILD) build-fuzz $(DEMO_DIR)
