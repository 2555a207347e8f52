# roadvib: two commands do everything on a fresh machine with Python >= 3.11 and make.
#   make demo   set up .venv and run the main job (results in out/)
#   make test   set up .venv with test extras, run ruff and the default test suite
PYTHON ?= python3
VENV   ?= .venv
PY      = $(VENV)/bin/python

.PHONY: demo test test-slow lint format bench clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

# The stamp is re-made whenever pyproject.toml changes, so new dependencies get installed.
$(VENV)/.installed: pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e '.[test]'
	touch $@

# The paper's case study: trapezoidal vs sinusoidal hump, results and report in out/.
demo: $(VENV)/.installed
	$(VENV)/bin/roadvib compare examples/paper_case_study.toml -o out/paper_case_study --force

test: $(VENV)/.installed lint
	$(PY) -m pytest

test-slow: $(VENV)/.installed
	$(PY) -m pytest -m ''

lint: $(VENV)/.installed
	$(VENV)/bin/ruff check src tests benchmarks examples
	$(VENV)/bin/ruff format --check src tests benchmarks examples

format: $(VENV)/.installed
	$(VENV)/bin/ruff format src tests benchmarks examples
	$(VENV)/bin/ruff check --fix src tests benchmarks examples

bench: $(VENV)/.installed
	for f in benchmarks/bench_*.py; do $(PY) $$f || exit 1; done

clean:
	rm -rf $(VENV) out build src/*.egg-info .pytest_cache .ruff_cache
