# kirigami_cli — make demo (design the bundled targets into out/), make test.
# Each target creates its own virtual environment on first use.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= out

DESIGNS  := $(wildcard designs/*.toml)
OUTPUTS  := $(patsubst designs/%.toml,$(OUT)/%.json,$(DESIGNS))
SOURCES  := $(shell find kirigami_cli -name '*.py')

.PHONY: demo designs test stress lint format bench clean speed-accuracy fig3 golden pictures gripper-rule \
	shell-refinement fig1-forces validate fidelity engine-fixture

demo: designs

designs: $(OUTPUTS)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

# One rule writes all four files of a design; a pattern rule with several targets
# is grouped, so `make -j` runs it once per design, and only stale designs rebuild.
$(OUT)/%.json $(OUT)/%.dxf $(OUT)/%.svg $(OUT)/%.png: designs/%.toml $(SOURCES) $(STAMP)
	$(BIN)/kirigami design $< -o $(OUT) --format dxf,svg,json,png

test: $(STAMP)
	$(BIN)/python -m pytest

# The property tests with many more examples (minutes): mutated targets through
# the library and the command, and interrupted writes at random moments.
stress: $(STAMP)
	KIRIGAMI_FUZZ_EXAMPLES=1000 KIRIGAMI_SIGNAL_EXAMPLES=100 $(BIN)/python -m pytest \
		tests/test_fuzz.py tests/test_hostile.py -k "mutated or interrupted"

lint: $(STAMP)
	$(BIN)/ruff check kirigami_cli tests bench
	$(BIN)/ruff format --check kirigami_cli tests bench
	$(BIN)/mypy

format: $(STAMP)
	$(BIN)/ruff format kirigami_cli tests bench
	$(BIN)/ruff check --fix kirigami_cli tests bench

# Speed benchmarks, each reporting ratios against a baseline measured in the same run.
bench: $(STAMP)
	$(BIN)/python bench/bench_design.py
	$(BIN)/python bench/bench_elastica.py
	$(BIN)/python bench/bench_forward.py
	$(BIN)/python bench/bench_dxf_import.py

clean:
	rm -rf $(OUT)

# Refresh the golden reports of the bundled designs, on purpose, after a change
# meant to alter them (review the diff before committing it).
golden: $(STAMP)
	$(BIN)/python tests/test_designs.py --update
	git diff --stat tests/golden

# Speed against accuracy of the inverse methods: out/speed-accuracy.{png,csv}
# (the README shows docs/speed-accuracy.*: copy them there on purpose).
speed-accuracy: $(STAMP)
	mkdir -p $(OUT)
	$(BIN)/python bench/speed_accuracy.py $(OUT)/speed-accuracy

# The README's pictures, made with its commands into out/ (six are 3D
# predictions); copy them to docs/ on purpose: out/droplet.png
# is docs/droplet-precursor.png, out/droplet-pred.png docs/droplet-predicted.png,
# out/NAME-pred.png docs/NAME-shell.png for NAME = wave, face, gripper and flower,
# out/fig1-circle-pred.png docs/circle-shell.png and out/knee-heater-knee.png
# docs/knee-heater-knee.png (about three minutes in all).
pictures: $(STAMP)
	$(BIN)/kirigami design designs/droplet.toml --format png -o $(OUT) -q
	$(BIN)/kirigami predict designs/droplet.toml --format png -o $(OUT) -q
	$(BIN)/kirigami predict designs/fig1/circle.toml --strain 0.3 --model shell --format png -o $(OUT) -q
	$(BIN)/kirigami predict designs/wave.toml --strain 0.2 --model shell --format png -o $(OUT) -q
	$(BIN)/kirigami predict designs/face.toml --strain 0.15 --model shell --format png -o $(OUT) -q
	$(BIN)/kirigami predict designs/gripper.toml --strain 0.3 --model shell --grip jaw \
		--format png -o $(OUT) -q
	$(BIN)/kirigami predict designs/flower.toml --model shell --grip jaw --format png -o $(OUT) -q
	$(BIN)/kirigami predict designs/knee-heater.toml --model shell --format png -o $(OUT) -q

# Fig. 3 of the paper: normalised K at the centre against k_bo and eps, and the
# |dK/K_max| vs |dk_b/k_bo| slope (printed).
fig3: $(STAMP)
	mkdir -p $(OUT)
	$(BIN)/python bench/fig3_curvature.py $(OUT)/fig3.png $(OUT)/fig3.csv

# The gripper's design rule: closing angle against k_bo and strain, 3D model, beside
# the paper's Fig. 7 (about 45 minutes); writes out/gripper-rule.{csv,png}: copy
# them to docs/ on purpose.
gripper-rule: $(STAMP)
	mkdir -p $(OUT)
	$(BIN)/python bench/gripper_rule.py $(OUT)/gripper-rule

# The 3D model (docs/shell-model.md), each a few minutes to tens of minutes:
# its refinement study on the Fig. 1 circle at eps = 0.30, the force against grip
# displacement of the three Fig. 1 sheets (the paper's Fig. 1g), and the validation
# table of every model beside PyElastica's rod network (validate-engine first).
shell-refinement: $(STAMP)
	$(BIN)/python bench/shell_refinement.py --levels 1,2,3 $(OUT)/shell-refinement

fig1-forces: $(STAMP)
	$(BIN)/python bench/fig1_forces.py $(OUT)/fig1-forces

# Time against error of every model (the 3D model at refinement 2 the reference);
# writes out/fidelity.{csv,png}: copy them to docs/ on purpose.
fidelity: $(STAMP)
	$(BIN)/python bench/fidelity.py --reference 2 --sheets circle,square,biconcave,droplet,vase \
		$(OUT)/fidelity

validate: $(STAMP) validate-engine
	$(BIN)/python bench/engine_fixture.py --engine $(OUT)/validation \
		--out $(OUT)/validation/pyelastica_circle.json
	@cmp -s $(OUT)/validation/pyelastica_circle.json tests/data/pyelastica_circle.json || \
		echo "note: the engine's circle differs from tests/data/pyelastica_circle.json (make engine-fixture)"
	$(BIN)/python -m pytest -m slow
	$(BIN)/python bench/shell_validation.py --refinement 1 --grip jaw \
		--engine $(OUT)/validation/engine_fig1.json $(OUT)/validation/fig1-models

# The small case of the engine's validation the default suite keeps, refreshed on
# purpose from out/validation (review the diff before committing it).
engine-fixture: $(STAMP)
	$(BIN)/python bench/engine_fixture.py --engine $(OUT)/validation
	git diff --stat tests/data

include bench/engine.mk
