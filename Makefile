# The two commands of README.md: `make demo` (the main job) and `make test` (the test suite). Each installs
# missing Debian packages (tools/install-deps.sh), configures and builds (Release) and runs.
BUILD ?= build
JOBS ?= $(shell nproc)
LAVAPIPE_ICD := /usr/share/vulkan/icd.d/lvp_icd.x86_64.json
# Tests run on Mesa lavapipe by default (deterministic CI); `make test ICD=system` uses the loader's choice.
ICD ?= lavapipe
ifeq ($(ICD),lavapipe)
  TEST_ENV := VK_DRIVER_FILES=$(LAVAPIPE_ICD)
else
  TEST_ENV :=
endif

.PHONY: all deps build test demo bench clean
all: build

deps:
	@tools/install-deps.sh

build: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release > $(BUILD).configure.log 2>&1 || (cat $(BUILD).configure.log; exit 1)
	@cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && $(TEST_ENV) ctest --output-on-failure

demo: build
	$(BUILD)/esam info
	$(BUILD)/esam bench all --reps 3

bench: build
	$(BUILD)/esam bench all --json $(BUILD)/bench.json

clean:
	rm -rf $(BUILD) $(BUILD).configure.log
