# skylight: set-up, demo, tests, extension build and benchmarks.
# `make demo` and `make test` create .venv/ on first use (pinned versions) and reuse it after.
#
# Two Pythons: 3.13 for Blender 5.1-5.3 (.venv/, bpy 5.3, the default) and 3.11 for Blender 4.2-5.0
# (.venv-blender42/, bpy 4.2 LTS). Each is found on PATH or among pyenv's versions.

PYTHON ?= $(shell scripts/find_python.sh 3.13)
PYTHON311 ?= $(shell scripts/find_python.sh 3.11)

VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.skylight-installed
VENV42 := .venv-blender42
PY42 := $(VENV42)/bin/python
STAMP42 := $(VENV42)/.skylight-installed
DOCSTAMP := $(VENV)/.skylight-docs-installed

.PHONY: demo test test-fast test-long test-blender42 test-real-blender extension bench \
	sample-blends docs clean

# $(call venv_of,VENV,INTERPRETER,VERSION,MAKE VARIABLE): keep VENV if it runs Python VERSION, else
# make it anew with INTERPRETER; where there is no such Python, one line says what to install.
venv_of = $(1)/bin/python -c 'import sys; sys.exit(sys.version_info[:2] != ($(subst .,$(comma),$(3))))' \
	2>/dev/null || { test -n "$(2)" || { echo "skylight: Python $(3) is needed and is not on PATH or \
	in pyenv: install it (pyenv install $(3)) or give it as make $(4)=/path/to/python$(3)"; exit 2; } \
	&& rm -rf $(1) && "$(2)" -m venv $(1); }
comma := ,

$(STAMP): requirements.txt requirements-test.txt
	@$(call venv_of,$(VENV),$(PYTHON),3.13,PYTHON)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-test.txt
	touch $(STAMP)

# The 4.2 venv takes requirements-test.txt with the pins of requirements-blender42.txt in place of
# those of the same names.
$(STAMP42): requirements.txt requirements-test.txt requirements-blender42.txt
	@$(call venv_of,$(VENV42),$(PYTHON311),3.11,PYTHON311)
	sed -n 's/^\([A-Za-z0-9_.-]*\)==.*/^\1==/p' requirements-blender42.txt > $(VENV42)/replaced-pins.txt
	cat requirements.txt requirements-test.txt | grep -v -e '^-r ' -f $(VENV42)/replaced-pins.txt \
		> $(VENV42)/requirements-kept.txt
	$(PY42) -m pip install --quiet --disable-pip-version-check -r requirements-blender42.txt \
		-r $(VENV42)/requirements-kept.txt
	touch $(STAMP42)

demo: $(STAMP)
	$(PY) scripts/demo.py

# Everything but the tests marked long (validations at a reduced size, reliability sweeps), which
# test-long runs; CI runs both.
test: $(STAMP)
	$(PY) -m pytest -m "not long"

test-fast: $(STAMP)
	$(PY) -m pytest -m "not slow"

test-long: $(STAMP)
	$(PY) -m pytest -m long

test-blender42: $(STAMP42)
	$(PY42) -m pytest -m "blender and not long"

# A real Blender executable (Debian 13's blender in a chroot, set up once per machine): the extension
# zip installed by Blender's own installer, headless jobs against the bpy module, and the GUI's panels
# screenshotted into out/ui/.
test-real-blender: $(STAMP)
	$(PY) -m pytest -m real_blender --real-blender

# The manual: docs/ and the docstrings of core/, built by MkDocs into site/ with warnings as errors.
$(DOCSTAMP): $(STAMP) requirements-docs.txt
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-docs.txt
	touch $(DOCSTAMP)

docs: $(DOCSTAMP)
	$(PY) -m mkdocs build --strict --quiet

extension: $(STAMP)
	$(PY) scripts/build_extension.py

# The committed sample scenes are saved by Blender 4.2, the oldest supported version, so that every
# supported Blender can open them (4.2 cannot read files saved by 5.0).
sample-blends: $(STAMP42)
	$(PY42) scripts/build_sample_office.py --overwrite

bench: $(STAMP)
	$(PY) -m benchmarks

clean:
	rm -rf build dist site .pytest_cache
