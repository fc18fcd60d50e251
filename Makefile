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

# The main job on the bundled data: the real recording ../shared/data/livingroom1-micro segmented online
# (built-in segmenter, training-free geometric baseline: no weights are bundled), then a synthetic scene
# with ground truth, segmented from its sam-like masks and scored by the instance-AP evaluator.
DEMO := $(BUILD)/demo
SHARED_DATA ?= ../shared/data
demo: build
	$(BUILD)/esam info
	$(BUILD)/esam run $(SHARED_DATA)/livingroom1-micro --out $(DEMO)/livingroom --every 2
	$(BUILD)/esam synth --out $(DEMO)/scene --seed 1 --frames 30 --force
	$(BUILD)/esam run $(DEMO)/scene --masks $(DEMO)/scene/masks/sam-like --out $(DEMO)/scene_run
	$(BUILD)/esam eval --pred $(DEMO)/scene_run --gt $(DEMO)/scene --json $(DEMO)/scene_eval.json
	@echo "outputs: $(DEMO)/livingroom and $(DEMO)/scene_run (instances.ply, instances.json, render.png, summary.json)"

bench: build
	$(BUILD)/esam bench all --json $(BUILD)/bench.json

clean:
	rm -rf $(BUILD) $(BUILD).configure.log
