# skylight: set-up, demo, tests, extension build and benchmarks.
# `make demo` and `make test` create .venv/ on first use (pinned versions) and reuse it after.

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.skylight-installed
VENV42 := .venv-blender42
PY42 := $(VENV42)/bin/python
STAMP42 := $(VENV42)/.skylight-installed

.PHONY: demo test test-blender42 extension bench sample-blends clean

CHECK_PYTHON := $(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else \
	"skylight needs Python 3.11 (bpy has wheels for 3.11 only): make PYTHON=/path/to/python3.11")'

$(STAMP): requirements.txt requirements-test.txt
	test -x $(PY) || { $(CHECK_PYTHON) && $(PYTHON) -m venv $(VENV); }
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-test.txt
	touch $(STAMP)

$(STAMP42): requirements.txt requirements-test.txt requirements-blender42.txt
	test -x $(PY42) || { $(CHECK_PYTHON) && $(PYTHON) -m venv $(VENV42); }
	grep -hv -e '^bpy==' -e '^-r ' requirements.txt requirements-test.txt > $(VENV42)/requirements-without-bpy.txt
	$(PY42) -m pip install --quiet --disable-pip-version-check -r requirements-blender42.txt -r $(VENV42)/requirements-without-bpy.txt
	touch $(STAMP42)

demo: $(STAMP)
	$(PY) scripts/demo.py

test: $(STAMP)
	$(PY) -m pytest

test-blender42: $(STAMP42)
	$(PY42) -m pytest -m blender

extension: $(STAMP)
	$(PY) scripts/build_extension.py

# The committed sample scenes are saved by Blender 4.2, the oldest supported version, so that every
# supported Blender can open them (4.2 cannot read files saved by 5.0).
sample-blends: $(STAMP42)
	$(PY42) scripts/build_sample_office.py --overwrite

bench: $(STAMP)
	$(PY) -m benchmarks

clean:
	rm -rf build dist .pytest_cache
