# PyElastica reference for the Fig. 1 sheets (bench/engine_pyelastica.py).
# Include from the Makefile (after PYTHON and OUT are set):  include bench/engine.mk
#
# The engine runs in its own virtual environment, .venv-engine, so that numba's
# numpy pin can never move the project's .venv. Everything comes from PyPI; the
# pins are the versions this reference was validated with (numba 0.68 accepts
# numpy 2.4). `make validate-engine` writes into $(ENGINE_OUT):
#   engine_fig1{.json,_summary.csv,_ribbons.csv}         circle 0.30, square 0.65, biconcave 1.47
#   engine_convergence{.json,_summary.csv,_ribbons.csv}  circle 0.30 at $(ENGINE_CONVERGENCE) elements
#   engine_variants{...}                                 $(ENGINE_VARIANTS), if any
#   engine_versions.txt                                  pip freeze of the engine venv
# On 2 cores: the three sheets ~8 min, with the default convergence check ~15 min,
# each variant 2-15 min more (ENGINE_CONVERGENCE= skips the check).
# A variant is KIND:OPTION=VALUE[+OPTION=VALUE], e.g. square:grip=hinge+caps=none.

PYTHON             ?= python3
OUT                ?= out
ENGINE_VENV        ?= .venv-engine
ENGINE_BIN         := $(ENGINE_VENV)/bin
ENGINE_STAMP       := $(ENGINE_VENV)/.installed
ENGINE_OUT         ?= $(OUT)/validation
ENGINE_PINS        := pyelastica==1.0.0 numba==0.68.1 llvmlite==0.50.0 numpy==2.4.6
ENGINE_CONVERGENCE ?= 12,16,24
ENGINE_VARIANTS    ?=
ENGINE_JOBS        ?= 2

.PHONY: validate-engine

$(ENGINE_STAMP): pyproject.toml bench/engine.mk
	$(PYTHON) -m venv $(ENGINE_VENV)
	echo '*' > $(ENGINE_VENV)/.gitignore
	$(ENGINE_BIN)/python -m pip install --quiet --upgrade pip
	$(ENGINE_BIN)/python -m pip install --quiet $(ENGINE_PINS) -e .
	touch $@

validate-engine: $(ENGINE_STAMP)
	mkdir -p $(ENGINE_OUT)
	$(ENGINE_BIN)/python -m pip freeze --exclude-editable > $(ENGINE_OUT)/engine_versions.txt
	$(ENGINE_BIN)/python bench/engine_pyelastica.py --out $(ENGINE_OUT) --jobs $(ENGINE_JOBS) \
		$(if $(ENGINE_CONVERGENCE),--convergence $(ENGINE_CONVERGENCE)) \
		$(if $(ENGINE_VARIANTS),--variants $(ENGINE_VARIANTS))
