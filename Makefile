# mpgrammar: `make demo` runs the main job, `make test` the tests. Both set up .venv first.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
TASK   ?= tictactoe
# Headless rendering through OSMesa where Debian's libosmesa6 is installed; elsewhere MuJoCo's
# default (rendering then reports that it is unavailable, and nothing else is affected).
GL     := $(if $(MUJOCO_GL),$(MUJOCO_GL),$(if $(shell ldconfig -p 2>/dev/null | grep libOSMesa),osmesa,))
RUN    := $(if $(GL),MUJOCO_GL=$(GL) ,)

.PHONY: demo test test-fast lint format bench clean

# Re-install whenever the project's metadata or pins change (a stale venv is rebuilt in place).
$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt torch==2.13.0
	$(BIN)/python -m pip install --quiet -c constraints.txt -e ".[dev]"
	touch $(STAMP)

demo: $(STAMP)
	$(RUN)$(BIN)/mpgrammar demo $(TASK)

test: $(STAMP)
	$(RUN)$(BIN)/python -m pytest -q

test-fast: $(STAMP)
	$(RUN)$(BIN)/python -m pytest -q -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(STAMP)
	$(BIN)/mpgrammar bench all

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache build *.egg-info
