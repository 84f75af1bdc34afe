# RSV — top-level entry points. `make` builds build/rsv; `make demo` runs the main job on a
# simulated sample; `make test` runs the whole suite, also under ASan + UBSan.
# Every target first installs missing Debian packages (scripts/install-deps.sh).

BUILD      ?= build
ASAN_BUILD ?= build-asan
JOBS       ?= $(shell nproc 2>/dev/null || echo 2)
DEMO_DIR   ?= demo

.PHONY: all deps e2e-deps build demo test test-release test-asan clean

all: build

deps:
	@./scripts/install-deps.sh

# playwright-core for the viewer's end-to-end test (from the npm registry; drives Debian's Chromium)
e2e-deps: deps
	@[ -d tests/e2e/node_modules/playwright-core ] || npm install --prefix tests/e2e --no-audit --no-fund --loglevel=error

build: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

demo: build
	@./scripts/demo.sh $(BUILD)/rsv $(DEMO_DIR)

test: test-release test-asan

test-release: build e2e-deps
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

test-asan: e2e-deps
	@cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=Debug -DRSV_SANITIZE=ON >/dev/null
	@cmake --build $(ASAN_BUILD) -j $(JOBS)
	@cd $(ASAN_BUILD) && ctest --output-on-failure -j $(JOBS)

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(DEMO_DIR)
