# Spline Motion: set-up, tests, demo, build and benchmark.
# Needs Python 3.13 (Blender 5.1 to 5.3, and make test), Python 3.11 for the older lines
# (4.2 LTS, 4.5 LTS, 5.0: make test-all), each with pip and venv; git and make.

# The Blender lines tested; the newest is the default (.venv, make test, demo, build, bench).
LINES  := 4.2 4.5 5.0 5.1 5.2 5.3
NEWEST := 5.3
VENV   := .venv
BIN    := $(VENV)/bin

comma := ,
# find_python(3.13): a command running Python 3.13: `python3.13` on PATH if it runs,
# else pyenv's newest 3.13.x (its interpreter by path, no shim), else nothing.
# Override with make PY313=/path/to/python3.13 (PY311 likewise).
find_python = $(shell \
  if python$(1) -c 'import sys; sys.exit(sys.version_info[:2] != ($(subst .,$(comma),$(1))))' >/dev/null 2>&1; then \
    echo python$(1); \
  elif command -v pyenv >/dev/null 2>&1; then \
    v=$$(pyenv versions --bare 2>/dev/null | grep -E '^$(subst .,\.,$(1))\.[0-9]+$$' | sort -V | tail -n 1); \
    if [ -n "$$v" ] && [ -x "$$(pyenv root)/versions/$$v/bin/python$(1)" ]; then echo "$$(pyenv root)/versions/$$v/bin/python$(1)"; fi; \
  fi)
ifeq ($(origin PY313),undefined)
PY313 := $(call find_python,3.13)
endif
ifeq ($(origin PY311),undefined)
PY311 := $(call find_python,3.11)
endif

# Per line: its venv and the Python it is built for (bpy 4.2-5.0 wheels are 3.11 only,
# 5.1 and later 3.13 only).
venv_of = $(if $(filter $(NEWEST),$(1)),$(VENV),.venv-$(1))
pyver_of = $(if $(filter 4.% 5.0,$(1)),3.11,3.13)
python_of = $(if $(filter 3.11,$(call pyver_of,$(1))),$(PY311),$(PY313))

# The suite, from the repository root. --rootdir=tests: the root holds the extension's
# __init__.py, which pytest would import as a package and fail on in a folder whose name
# is not a Python identifier (a clone in /tmp/ci-farm).
PYTEST = -m pytest --rootdir=tests tests

# Blender's own extension builder, inside the newest bpy.
EXT_TOOL = $(VENV)/lib/python3.13/site-packages/bpy/$(NEWEST)/scripts/addons_core/bl_pkg/cli/blender_ext.py

.PHONY: venv test lint demo build bench clean test-all $(addprefix test-,$(LINES)) $(addprefix venv-,$(LINES))

# One venv per line, made on demand from its exact pins; `make venv-4.2` makes one alone.
define LINE_RULES
$(call venv_of,$(1))/.installed: requirements-$(1).txt
	@[ -n "$(call python_of,$(1))" ] || { echo "Blender $(1) needs Python $(call pyver_of,$(1)): install it (pyenv install $(call pyver_of,$(1)), or your system's python$(call pyver_of,$(1)) with venv) or run make PY$(subst .,,$(call pyver_of,$(1)))=/path/to/python$(call pyver_of,$(1))"; exit 1; }
	rm -rf $(call venv_of,$(1))
	$(call python_of,$(1)) -m venv $(call venv_of,$(1))
	$(call venv_of,$(1))/bin/python -m pip install --quiet --upgrade pip
	$(call venv_of,$(1))/bin/python -m pip install --quiet -r requirements-$(1).txt
	touch $$@

venv-$(1): $(call venv_of,$(1))/.installed

test-$(1): $(call venv_of,$(1))/.installed
	$(call venv_of,$(1))/bin/python $(PYTEST)
endef
$(foreach line,$(LINES),$(eval $(call LINE_RULES,$(line))))

venv: venv-$(NEWEST)

lint: venv
	$(BIN)/ruff check .

test: lint test-$(NEWEST)

test-all: test $(addprefix test-,$(filter-out $(NEWEST),$(LINES)))

demo: venv
	$(BIN)/python -m demo

build: venv
	mkdir -p dist
	$(BIN)/python $(EXT_TOOL) validate .
	$(BIN)/python $(EXT_TOOL) build --source-dir . --output-dir dist

bench: venv
	$(BIN)/python -m bench

clean:
	rm -rf dist demo_output .pytest_cache .ruff_cache
