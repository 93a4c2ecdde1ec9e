# Two commands for users: `make demo` (the main job) and `make test` (the whole suite).
# Both set up .venv first; the set-up is idempotent and a no-op when nothing changed.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
PACKAGES := uav_common ph_planner vo_avoider backstep_tracker uav_sim uav_bringup uav_eval
OUT ?= out/demo

# Every ROS process started from here stays on loopback (DEVELOPERS.md, TOOLCHAIN.md).
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST

.PHONY: setup demo test lint bench clean help

help:
	@echo 'make demo   fly the paper section 5 mission over DDS, record a bag, draw figures 3-8 into $(OUT)/'
	@echo 'make test   lint and run the whole test suite'
	@echo 'make setup  create .venv with pinned dependencies and editable installs'
	@echo 'make mutation  mutation testing of pure cores with mutmut (by hand, not in CI; MUTATION_MODULES=...)'
	@echo 'make bench  run the benchmarks (by hand; results go to docs/BENCHMARKS.md)'

setup: $(STAMP)

$(STAMP): requirements.lock $(foreach p,$(PACKAGES),src/$(p)/setup.py) scripts/check_python.py
	@$(PYTHON) scripts/check_python.py
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.lock
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation --use-pep517 \
		$(foreach p,$(PACKAGES),-e src/$(p))
	@touch $(STAMP)

demo: setup
	@rm -rf $(OUT) && mkdir -p $(OUT)
	$(BIN)/ph-plan --plot $(OUT)/ph_path.png --json-out $(OUT)/ph_path.json
	$(BIN)/uav-mission --record $(OUT)/bag --result $(OUT)/result.json --log-dir $(OUT)/run
	$(BIN)/uav-bag info $(OUT)/bag
	$(BIN)/uav-bag plot $(OUT)/bag -o $(OUT)/figures --safety-radius 5.0
	@echo "demo: figures in $(OUT)/figures, result in $(OUT)/result.json, bag in $(OUT)/bag"

lint: setup
	$(BIN)/ruff check .

test: setup
	$(BIN)/ruff check .
	$(BIN)/python -m pytest

bench: setup
	$(BIN)/python bench/bench_ph.py

clean:
	rm -rf $(VENV) build install log out .pytest_cache .ruff_cache

include mk/mutation.mk
