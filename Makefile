# The two commands of the README:
#   make run    set up, then run the whole pipeline (the paper, end to end)
#   make test   set up, then run every check CI runs
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out

GFOOTBALL ?= gfootball==2.10.2
GFOOTBALL_WHEELS ?= .cache/gfootball

.PHONY: run test lint typecheck bench clean architecture football studio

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
	@failed=""; for b in $(BENCHMARKS); do echo "== $$b"; $(BIN)/python $$b || failed="$$failed $$b"; \
	done; if [ -n "$$failed" ]; then echo "failed:$$failed"; exit 1; fi

architecture: $(VENV)/.installed
	$(BIN)/python docs/tools/import_graph.py docs/architecture.png

clean:
	rm -rf $(VENV) $(OUT) build *.egg-info studio/node_modules etkb/studio/static

# The rule studio's editor (etkb studio, docs/studio.md): CodeMirror 6 and its LSP client
# from npm, at the versions of studio/package-lock.json, bundled by esbuild into the
# package's static files. The bundle is a build product: git-ignored, never committed.
STUDIO_BUNDLE := etkb/studio/static/studio.js

studio: $(STUDIO_BUNDLE)

$(STUDIO_BUNDLE): studio/package.json studio/package-lock.json studio/src/studio.js
	cd studio && npm ci --no-audit --no-fund
	cd studio && npm run --silent build

# Google Research Football (the football extra, docs/football.md). Its engine compiles
# from the sdist, and its build script imports psutil with the python3 on PATH, so the
# wheel is built once without build isolation into a git-ignored cache and installed
# from there; the Debian packages of docs/football.md must be installed first.
football: $(VENV)/.installed
	$(BIN)/python -m pip install --quiet psutil six wheel
	@if ! ls '$(GFOOTBALL_WHEELS)'/gfootball-*.whl >/dev/null 2>&1; then \
	    echo "building $(GFOOTBALL) into $(GFOOTBALL_WHEELS) (several minutes)"; \
	    PATH="$(abspath $(BIN)):$$PATH" $(BIN)/python -m pip wheel --quiet --no-deps \
	        --no-build-isolation '$(GFOOTBALL)' -w '$(GFOOTBALL_WHEELS)'; fi
	$(BIN)/python -m pip install --quiet '$(GFOOTBALL_WHEELS)'/gfootball-*.whl
	$(BIN)/python -m pip install --quiet -e '.[test,football]'
