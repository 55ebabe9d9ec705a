# The two commands of the README:
#   make run    set up, then run the whole pipeline (the paper, end to end)
#   make test   set up, then run every check CI runs
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out

RCSS_TARBALL ?= ../shared/vendor/rcssserver-19.0.0.tar.gz
RCSS_CACHE ?= .cache/rcssserver
RCSS_BIN := $(RCSS_CACHE)/build/rcssserver

GFOOTBALL ?= gfootball==2.10.2
GFOOTBALL_WHEELS ?= .cache/gfootball

.PHONY: run test lint typecheck bench clean rcssserver architecture football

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

bench: $(VENV)/.installed
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	for b in benchmarks/bench_*.py; do $(BIN)/python $$b || exit 1; done

architecture: $(VENV)/.installed
	$(BIN)/python docs/tools/import_graph.py docs/architecture.png

clean:
	rm -rf $(VENV) $(OUT) build *.egg-info

# The RoboCup Soccer Simulator 2D server, built once from the upstream release tarball
# into a git-ignored cache (see docs/rcss.md). Never copies the server's source into
# the repository; the build folder lives outside the unpacked source. It replaces
# only src/ and build/ folders it made itself (marked by .etkb-rcssserver).
rcssserver: $(RCSS_BIN)

$(RCSS_BIN):
	@test -f '$(RCSS_TARBALL)' || { echo "rcssserver: no tarball at $(RCSS_TARBALL) (set RCSS_TARBALL=...)"; exit 2; }
	@if [ '$(RCSS_CACHE)' != .cache/rcssserver ] && \
	    { [ -e '$(RCSS_CACHE)/src' ] || [ -e '$(RCSS_CACHE)/build' ]; } && \
	    [ ! -f '$(RCSS_CACHE)/.etkb-rcssserver' ]; then \
	    echo "rcssserver: $(RCSS_CACHE) holds src/ or build/ that make rcssserver did not create; set another RCSS_CACHE"; \
	    exit 2; fi
	rm -rf '$(RCSS_CACHE)/src' '$(RCSS_CACHE)/build'
	mkdir -p '$(RCSS_CACHE)/src' '$(RCSS_CACHE)/build'
	touch '$(RCSS_CACHE)/.etkb-rcssserver'
	tar -xzf '$(RCSS_TARBALL)' -C '$(RCSS_CACHE)/src' --strip-components=1
	cd '$(RCSS_CACHE)/build' && cmake -DCMAKE_BUILD_TYPE=Release ../src >cmake.log
	$(MAKE) -C '$(RCSS_CACHE)/build' -j2 RCSSServer >'$(RCSS_CACHE)/make.log'
	@echo "rcssserver built: $(RCSS_BIN)"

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
