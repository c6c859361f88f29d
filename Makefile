VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test bench lint clean clean-numba

$(PY):
	python3 -m venv $(VENV)

$(STAMP): $(PY) pyproject.toml setup.py
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[all,test,bench,dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/uwrctl demo --out results

test: $(STAMP)
	$(PY) tools/warm_kernels.py
	$(PY) -m pytest -q

bench: $(STAMP)
	$(VENV)/bin/uwrctl bench --json results/bench.json

lint: $(STAMP)
	$(VENV)/bin/ruff check uwrctl_pin tests benchmarks examples tools
	$(VENV)/bin/mypy

clean: clean-numba
	rm -rf $(VENV) results build dist *.egg-info

# numba's caches (keyed on each kernel's own file: see docs/design.md, "The engine")
clean-numba:
	find uwrctl_pin -name '*.nbi' -delete -o -name '*.nbc' -delete
