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

# The main job: the shipped model (models/esam-small.safetensors, trained by tools/train on synthetic scenes)
# segments a held-out synthetic scene (seed 900, never trained on) from its sam-like masks, online, and is
# scored against the ground truth beside the training-free geometric baseline on the same scene and masks;
# then the real recording ../shared/data/livingroom1-micro (every 2nd frame, built-in segmenter, geometric
# baseline: the small model knows synthetic rooms only).
DEMO := $(BUILD)/demo
SHARED_DATA ?= ../shared/data
MODEL ?= models/esam-small.safetensors
DEMO_SCENE := $(DEMO)/scene_seed900
demo: build
	@test -f $(MODEL) || (echo "$(MODEL) is missing: train one with tools/train (models/README.md)"; exit 1)
	$(BUILD)/esam info
	$(BUILD)/esam synth --out $(DEMO_SCENE) --seed 900 --frames 40 --force
	$(BUILD)/esam run $(DEMO_SCENE) --masks $(DEMO_SCENE)/masks/sam-like --weights $(MODEL) --out $(DEMO)/learned
	$(BUILD)/esam eval --pred $(DEMO)/learned --gt $(DEMO_SCENE) --json $(DEMO)/learned_eval.json
	$(BUILD)/esam run $(DEMO_SCENE) --masks $(DEMO_SCENE)/masks/sam-like --merge geometric --out $(DEMO)/geometric
	$(BUILD)/esam eval --pred $(DEMO)/geometric --gt $(DEMO_SCENE) --json $(DEMO)/geometric_eval.json
	@if [ -d $(SHARED_DATA)/livingroom1-micro ]; then \
	  $(BUILD)/esam run $(SHARED_DATA)/livingroom1-micro --out $(DEMO)/livingroom --every 2; \
	else echo "$(SHARED_DATA)/livingroom1-micro not found: skipping the real recording"; fi
	@/usr/bin/python3 tools/train/demo_table.py $(DEMO)/learned_eval.json $(DEMO)/geometric_eval.json
	@echo "outputs: $(DEMO)/learned, $(DEMO)/geometric, $(DEMO)/livingroom (instances.ply, instances.json, render.png, summary.json)"

bench: build
	$(BUILD)/esam bench all --json $(BUILD)/bench.json

clean:
	rm -rf $(BUILD) $(BUILD).configure.log
