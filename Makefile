# roadvib: two commands do everything on a fresh machine with Python >= 3.11 and make.
#   make demo   set up .venv and run the main job (results in out/)
#   make test   set up .venv with test extras, run ruff, mypy and the default test suite
#   make typecheck  mypy --strict on the checked modules ([tool.mypy] in pyproject.toml)
# Both install the tested versions of requirements/constraints.txt.
#   make test-newest  the default suite against the newest releases (a library's nightly CI)
#   make lock         rewrite requirements/constraints.txt from the newest-versions venv
PYTHON      ?= python3
VENV        ?= .venv
PY           = $(VENV)/bin/python
CONSTRAINTS ?= requirements/constraints.txt
NEWEST      ?= .venv-newest

.PHONY: demo test test-slow test-newest lock lint typecheck format bench clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

# The stamp is re-made whenever pyproject.toml or the constraints change, so new
# dependencies get installed.
$(VENV)/.installed: pyproject.toml $(CONSTRAINTS) | $(PY)
	$(PY) -m pip install --quiet -c $(CONSTRAINTS) -e '.[test]'
	touch $@

# The paper's case study: trapezoidal vs sinusoidal hump, results and report in out/.
demo: $(VENV)/.installed
	$(VENV)/bin/roadvib compare examples/paper_case_study.toml -o out/paper_case_study --force

# pytest exits 5 when it collected no test: a failure here, and said so.
NO_TESTS = rc=$$?; if [ $$rc -eq 5 ]; then echo "pytest collected no tests (exit 5): failing" >&2; fi; exit $$rc

test: $(VENV)/.installed lint typecheck
	$(PY) -m pytest; $(NO_TESTS)

# A fresh venv with the newest releases that pyproject.toml's ranges allow (no constraints).
test-newest:
	rm -rf $(NEWEST)
	$(PYTHON) -m venv $(NEWEST)
	$(NEWEST)/bin/python -m pip install --quiet --upgrade pip
	$(NEWEST)/bin/python -m pip install --quiet --upgrade -e '.[test]'
	$(NEWEST)/bin/python -m pip list --format=freeze | grep -iE '^(numpy|scipy|numba|matplotlib|scikit-fem|dask|pandas|xarray|obspy)=='
	$(NEWEST)/bin/python -m pytest; $(NO_TESTS)

lock: $(NEWEST)/bin/python
	{ sed -n '/^#/p' $(CONSTRAINTS); $(NEWEST)/bin/python -m pip freeze --exclude-editable | grep -v '^roadvib'; } > $(CONSTRAINTS).new
	mv $(CONSTRAINTS).new $(CONSTRAINTS)

test-slow: $(VENV)/.installed
	$(PY) -m pytest -m ''; $(NO_TESTS)

lint: $(VENV)/.installed
	$(VENV)/bin/ruff check src tests benchmarks examples
	$(VENV)/bin/ruff format --check src tests benchmarks examples

# mypy --strict on the modules listed in pyproject.toml's [tool.mypy] files (docs/python.md,
# "Typing"); its cache is .mypy_cache (a warm run takes a few seconds).
typecheck: $(VENV)/.installed
	$(PY) -m mypy

format: $(VENV)/.installed
	$(VENV)/bin/ruff format src tests benchmarks examples
	$(VENV)/bin/ruff check --fix src tests benchmarks examples

# Every benchmark (benchmarks/README.md); BENCH=--quick gives the long ones a small size.
bench: $(VENV)/.installed
	$(PY) benchmarks/run_all.py $(BENCH)

clean:
	rm -rf $(VENV) $(NEWEST) out build src/*.egg-info .pytest_cache .ruff_cache .mypy_cache
