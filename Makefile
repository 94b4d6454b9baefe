# Fresh-machine entry points: `make demo` (main job on the defaults) and `make test`.
PYTHON ?= python3
VENV   ?= .venv
PY      = $(VENV)/bin/python
STAMP   = $(VENV)/.installed

.PHONY: demo test bench lint system clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	touch $(STAMP)

system:
	bash scripts/install-system-deps.sh

demo: system $(STAMP)
	$(VENV)/bin/taskcentric toc optimize --task shaving --env bed --budget paper --out out/shaving
	$(VENV)/bin/taskcentric toc evaluate --result out/shaving/result.json --trials 200

# the tests in TEST_WORKERS processes (a file each), then the real-time ones alone
TEST_WORKERS ?= 2
test: system $(STAMP)
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile -m "not realtime"
	$(PY) -m pytest -q -m realtime

bench: $(STAMP)
	mkdir -p out
	$(PY) benchmarks/bench_reach.py --json out/bench_reach.json
	$(PY) benchmarks/bench_toc.py --json out/bench_toc.json
	$(PY) benchmarks/bench_query.py --json out/bench_query.json

lint: $(STAMP)
	$(VENV)/bin/ruff check src tests benchmarks

clean:
	rm -rf $(VENV) out
