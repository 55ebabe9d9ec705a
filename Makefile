# The two commands of the README:
#   make run    set up, then run the whole pipeline (the paper, end to end)
#   make test   set up, then run every check CI runs
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out

.PHONY: run test lint typecheck bench clean architecture

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

run: $(VENV)/.installed
	$(BIN)/etkb reproduce --out $(OUT) --seed 0

test: $(VENV)/.installed
	$(BIN)/ruff check etkb tests benchmarks docs/tools
	$(BIN)/mypy -p etkb
	$(BIN)/lint-imports
	$(BIN)/python -m pytest tests etkb docs README.md

# Every benchmark script, the ones that write the docs' tables included (harness.py is
# what they share, not a benchmark); each prints its machine, cores and load.
BENCHMARKS := $(filter-out benchmarks/harness.py,$(sort $(wildcard benchmarks/*.py)))

bench: $(VENV)/.installed
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	for b in $(BENCHMARKS); do echo "== $$b"; $(BIN)/python $$b || exit 1; done

architecture: $(VENV)/.installed
	$(BIN)/python docs/tools/import_graph.py docs/architecture.png

clean:
	rm -rf $(VENV) $(OUT) build *.egg-info
