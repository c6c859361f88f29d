# make demo / make test: install the locked set (constraints.txt: every package pinned, test
# tools and type checker included) into .venv, so a fresh machine gets what CI ran.
# make test-latest: the newest versions pyproject.toml's ranges allow, in .venv-latest, the
# same suite (to see a new release's breakage before users do).
# make lock: regenerate constraints.txt from the newest versions (then run make test).
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
LATEST := .venv-latest
EXTRAS := .[all,test,bench,dev]

.PHONY: demo test test-latest lock bench lint clean clean-numba

$(PY):
	python3 -m venv $(VENV)

# uv (pinned in the lock) installs the locked set, faster than pip (the same packages, pip
# freeze identical). Where uv cannot be installed, pip does it. uv reads no pip
# configuration: a machine's pip find-links (PIP_FIND_LINKS, a local wheel folder) is
# handed to it. It compiles the bytecode as pip does: where PYTHONDONTWRITEBYTECODE is set
# (this machine) nothing else would, and every import of every test's process would
# compile its sources again (the suite 44 % slower).
ifneq ($(PIP_FIND_LINKS),)
export UV_FIND_LINKS ?= $(PIP_FIND_LINKS)
endif
UV := $(VENV)/bin/uv

# The build backend too (setuptools, wheel) comes from the lock: no build isolation.
$(STAMP): $(PY) pyproject.toml setup.py constraints.txt
	if $(PY) -m pip install --quiet -c constraints.txt uv; then \
	    $(UV) pip install --python $(PY) --quiet -c constraints.txt pip setuptools wheel && \
	    $(UV) pip install --python $(PY) --quiet --compile-bytecode --no-build-isolation \
	        -c constraints.txt -e '$(EXTRAS)'; \
	else \
	    $(PY) -m pip install --quiet -c constraints.txt pip setuptools wheel && \
	    $(PY) -m pip install --quiet --no-build-isolation -c constraints.txt -e '$(EXTRAS)'; \
	fi
	$(PY) -m pip check
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/uwrctl demo --out results

test: $(STAMP)
	$(PY) tools/warm_kernels.py
	$(PY) -m pytest -q

# Always a fresh resolve: the newest releases of today, not the ones of the last run.
test-latest:
	rm -rf $(LATEST)
	python3 -m venv $(LATEST)
	$(LATEST)/bin/python -m pip install --quiet --upgrade pip setuptools wheel
	$(LATEST)/bin/python -m pip install --quiet --upgrade --upgrade-strategy eager -e '$(EXTRAS)'
	$(LATEST)/bin/python -m pip check
	$(LATEST)/bin/python -m pip freeze --exclude-editable > $(LATEST)/versions.txt
	$(LATEST)/bin/python tools/warm_kernels.py
	$(LATEST)/bin/python -m pytest -q

lock:
	$(MAKE) --no-print-directory test-latest
	python3 tools/write_lock.py $(LATEST) constraints.txt

bench: $(STAMP)
	$(VENV)/bin/uwrctl bench --json results/bench.json

lint: $(STAMP)
	$(VENV)/bin/ruff check uwrctl_pin tests benchmarks examples tools
	$(VENV)/bin/mypy

clean: clean-numba
	rm -rf $(VENV) $(LATEST) results build dist *.egg-info

# numba's caches (keyed on each kernel's own file: see docs/design.md, "The engine")
clean-numba:
	find uwrctl_pin -name '*.nbi' -delete -o -name '*.nbc' -delete
