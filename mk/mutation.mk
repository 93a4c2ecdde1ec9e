# `make mutation` (included by the Makefile), mutation testing of pure modules
# with mutmut (run by hand, not in CI; several minutes per module on one core).
#
# Why a staging folder per module: mutmut 3 derives a module's import name from its path
# relative to the folder it runs in (stripping only a leading `src.`), so from the repository
# root src/vo_avoider/vo_avoider/cones.py would be `vo_avoider.vo_avoider.cones`, and the
# tests' `import vo_avoider.cones` would not match (mutmut stops: "tests recorded trampoline
# hits but none match any mutant key"). In the staging folder the package sits at the root
# (<pkg>/<module>.py), mutmut puts its mutants/ copy first on sys.path, and that copy wins over
# the editable install (setuptools' editable finder is appended to sys.meta_path, after the
# normal path search). The project's pyproject.toml (pytest settings) and tests/ are copied in.
#

MUTMUT_VERSION := 3.10.0
MUTATION_DIR := build/mutation
# One worker: the machines this runs on are small; raise with `make mutation MUTATION_JOBS=2`.
MUTATION_JOBS ?= 1
# Deterministic hypothesis examples (tests/conftest.py profile 'ci': derandomize=True), so a
# mutant is killed or not the same way on every run.
MUTATION_HYPOTHESIS_PROFILE ?= ci
# Modules to mutate, by short name; `make mutation MUTATION_MODULES=frenet` runs one.
MUTATION_MODULES ?= cones frenet dynamics laws poly quintic quintic_batch interrupt design bands
# Per module: the source file (src/<pkg>/<pkg>/<module>.py) and the test files that exercise
# it (space separated). Only these tests run: the full suite has multi-process DDS tests.
MUTATION_SRC_cones := src/vo_avoider/vo_avoider/cones.py
MUTATION_TESTS_cones := tests/vo_avoider/test_vo_cones.py
MUTATION_SRC_dynamics := src/uav_sim/uav_sim/dynamics.py
MUTATION_TESTS_dynamics := tests/uav_sim/test_dynamics.py tests/uav_sim/test_roll_in.py \
	tests/uav_sim/test_dynamics_mutation.py
MUTATION_SRC_frenet := src/backstep_tracker/backstep_tracker/frenet.py
MUTATION_TESTS_frenet := tests/backstep_tracker/test_tracker_frenet.py \
	tests/backstep_tracker/test_tracker_paths.py
MUTATION_SRC_laws := src/backstep_tracker/backstep_tracker/laws.py
MUTATION_TESTS_laws := tests/backstep_tracker/test_tracker_laws.py \
	tests/backstep_tracker/test_tracker_convergence.py tests/backstep_tracker/test_slew.py \
	tests/backstep_tracker/test_curvature_limit.py tests/backstep_tracker/test_laws_properties.py \
	tests/backstep_tracker/test_laws_lookahead.py tests/backstep_tracker/test_laws_tracker.py
# quintic.py was split (issue 11) into poly.py, quintic.py and quintic_batch.py; one test set
MUTATION_SRC_quintic := src/ph_planner/ph_planner/quintic.py
MUTATION_TESTS_quintic := tests/ph_planner/test_quintic.py \
	tests/ph_planner/test_quintic_properties.py
MUTATION_SRC_poly := src/ph_planner/ph_planner/poly.py
MUTATION_TESTS_poly := $(MUTATION_TESTS_quintic)
MUTATION_SRC_quintic_batch := src/ph_planner/ph_planner/quintic_batch.py
MUTATION_TESTS_quintic_batch := $(MUTATION_TESTS_quintic)
MUTATION_SRC_interrupt := src/vo_avoider/vo_avoider/interrupt.py
MUTATION_TESTS_interrupt := tests/vo_avoider/test_vo_decision.py \
	tests/vo_avoider/test_interrupt_properties.py
MUTATION_SRC_design := src/ph_planner/ph_planner/design.py
MUTATION_TESTS_design := tests/ph_planner/test_design.py tests/ph_planner/test_g2_transition.py \
	tests/ph_planner/test_design_mutation.py
MUTATION_SRC_bands := src/vo_avoider/vo_avoider/bands.py
MUTATION_TESTS_bands := tests/vo_avoider/test_bands.py tests/vo_avoider/test_bands_roll_in.py \
	tests/vo_avoider/test_bands_mutation.py

# <pkg> of src/<pkg>/<pkg>/<module>.py, and <pkg>/<module>.py
mutation_pkg = $(word 2,$(subst /, ,$(MUTATION_SRC_$(1))))
mutation_rel = $(patsubst src/$(call mutation_pkg,$(1))/%,%,$(MUTATION_SRC_$(1)))
# a TOML list of quoted strings
mutation_toml_list = [$(subst $(space),$(comma) ,$(foreach t,$(1),'$(t)'))]
comma := ,
empty :=
space := $(empty) $(empty)

# mutation-<module> must not be .PHONY: make skips implicit (pattern) rules for phony targets,
# and would then silently do nothing; FORCE makes it run every time instead.
.PHONY: mutation mutation-tool FORCE
FORCE:

mutation: $(addprefix mutation-,$(MUTATION_MODULES))
	@echo 'mutation: scores'
	@for m in $(MUTATION_MODULES); do \
		$(BIN)/python -c 'import json, sys; s = json.load(open(sys.argv[2])); \
t = s["total"] - s["skipped"] - s["no_tests"]; \
print("  %-8s mutants %4d  killed %4d  survived %4d  timeout %3d  suspicious %3d  no_tests %3d  score %5.1f%%" \
% (sys.argv[1], s["total"], s["killed"], s["survived"], s["timeout"], s["suspicious"], s["no_tests"], \
100.0 * (s["killed"] + s["timeout"]) / max(t, 1)))' \
			$$m $(MUTATION_DIR)/$$m/mutants/mutmut-cicd-stats.json || exit 1; \
	done
	@echo 'mutation: survivors in $(MUTATION_DIR)/<module>/survivors.txt;' \
		'diff of one: cd $(MUTATION_DIR)/<module> && $(abspath $(BIN))/mutmut show NAME'

# mutmut is not in requirements.lock (a by-hand tool): install it into .venv when missing.
# It only adds packages (libcst, textual, rich, setproctitle, ...); no pinned version changes.
mutation-tool: setup
	@$(BIN)/python -c 'import importlib.metadata as m, sys; \
sys.exit(m.version("mutmut") != "$(MUTMUT_VERSION)")' 2>/dev/null \
	|| $(BIN)/python -m pip install --quiet --disable-pip-version-check mutmut==$(MUTMUT_VERSION)

# `--tb=no`: pytest formats no traceback of a killed mutant (over a mutated module of ~10000
# lines that took ~5 s per killed mutant of laws.py; 0.8 s without).
# Each run starts from a fresh staging folder (mutmut caches results in mutants/, keyed on the
# source; a fresh folder keeps a stale cache from hiding a changed test).
mutation-%: mutation-tool FORCE
	@test -n '$(MUTATION_SRC_$*)' || { echo 'mutation: unknown module $*'; exit 2; }
	rm -rf $(MUTATION_DIR)/$* && mkdir -p $(MUTATION_DIR)/$*
	cp -r src/$(call mutation_pkg,$*)/$(call mutation_pkg,$*) $(MUTATION_DIR)/$*/
	cp -r tests pyproject.toml $(MUTATION_DIR)/$*/
	find $(MUTATION_DIR)/$* -name __pycache__ -prune -exec rm -rf {} +
	printf '%s\n' '' '[tool.mutmut]' \
		"source_paths = ['$(call mutation_pkg,$*)']" \
		"only_mutate = ['$(call mutation_rel,$*)']" \
		"pytest_add_cli_args_test_selection = $(call mutation_toml_list,$(MUTATION_TESTS_$*))" \
		"pytest_add_cli_args = ['--tb=no']" \
		>> $(MUTATION_DIR)/$*/pyproject.toml
	cd $(MUTATION_DIR)/$* && HYPOTHESIS_PROFILE=$(MUTATION_HYPOTHESIS_PROFILE) \
		$(abspath $(BIN))/mutmut run --max-children $(MUTATION_JOBS) > run.log 2>&1 \
		|| { tail -c 3000 run.log | tr '\r' '\n' | tail -30; exit 1; }
	cd $(MUTATION_DIR)/$* && $(abspath $(BIN))/mutmut results > survivors.txt \
		&& $(abspath $(BIN))/mutmut export-cicd-stats > /dev/null
	@echo "mutation-$*: $$(grep -c . $(MUTATION_DIR)/$*/survivors.txt || true) not killed" \
		"(list: $(MUTATION_DIR)/$*/survivors.txt, log: $(MUTATION_DIR)/$*/run.log)"
