# The two commands of the README: `make reproduce` and `make test`. Both build .venv from environment.lock
# first when it is missing or older than the lock.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
CORES ?= 2
CONFIG ?= config/default.yaml
# The profile name, results/$(PROFILE)/ (a comment after a value would keep the spaces before it).
PROFILE ?= $(notdir $(basename $(CONFIG)))
# After a failed run of profile $(1): when the folder is locked, how to unlock it.
lock_hint = { rc=$$?; if ls .snakemake/locks/*.lock >/dev/null 2>&1; then echo "the folder is locked (by \
another run, or by one that was killed): make unlock CONFIG=$(1) unlocks it unless processes of that run \
are still alive, which it names"; fi; exit $$rc; }

.PHONY: reproduce test test-quick lint format bench times record learnability study study-summary smoke dry-run unlock \
	clean-venv

$(STAMP): environment.lock pyproject.toml
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade "pip==26.3"
	$(BIN)/python -m pip install -q --no-deps -r environment.lock
	$(BIN)/python -m pip install -q --no-deps --no-build-isolation -e .
	$(BIN)/python -m pip check
	touch $(STAMP)

reproduce: $(STAMP)
	$(BIN)/snakemake --cores $(CORES) --rerun-incomplete --configfile $(CONFIG) || $(call lock_hint,$(CONFIG))

smoke: $(STAMP)
	$(BIN)/snakemake --cores $(CORES) --rerun-incomplete --configfile config/smoke.yaml || $(call lock_hint,config/smoke.yaml)

unlock: $(STAMP)   # snakemake --unlock, refused (naming them) while processes of a run in this folder live
	$(BIN)/python -m vtao_lib.jobs.survivors
	$(BIN)/snakemake --unlock --configfile $(CONFIG)

dry-run: $(STAMP)
	$(BIN)/snakemake --dry-run --configfile $(CONFIG)

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest

test-quick: $(STAMP)   # the tests without the workflow's real runs (pytest -m "not slow"): the quick loop
	$(BIN)/python -m pytest -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python .ci/lint_workflow.py

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(STAMP)
	$(BIN)/python benchmarks/env_speed.py --config $(CONFIG) --out results/benchmarks/env_speed.json
	$(BIN)/python benchmarks/dataset_speed.py --config $(CONFIG) --out results/benchmarks/dataset_speed.json
	$(BIN)/python benchmarks/retarget_speed.py --out results/benchmarks/retarget_speed.json
	$(BIN)/python benchmarks/model_speed.py --out results/benchmarks/model_speed.json
	$(BIN)/python benchmarks/rl_speed.py --config $(CONFIG) --out results/benchmarks/rl_speed.json

times: $(STAMP)   # the workflow's benchmark: files summed per rule
	$(BIN)/python benchmarks/workflow_summary.py --profile $(PROFILE) --out out/$(PROFILE)/workflow_times.json

record: $(STAMP)   # the run in out/$(PROFILE)/ becomes the committed record results/$(PROFILE)/ (then git add it)
	$(BIN)/python -m vtao_lib.jobs.record out/$(PROFILE) results/$(PROFILE)

learnability: $(STAMP)   # about 50 min on 2 cores at the default scale
	$(BIN)/python benchmarks/learnability.py --config $(CONFIG) --out artifacts/learnability

ARM ?= honest_sac_mujoco
SEED ?= 0
MINUTES ?= 40
study: $(STAMP)   # one arm of the learnability study (config/study/$(ARM).yaml); resumes where it stopped
	$(BIN)/python benchmarks/study.py --arm $(ARM) --seed $(SEED) --minutes $(MINUTES)

study-summary: $(STAMP)   # results/benchmarks/learnability_study.{csv,md,png} from every arm run so far
	$(BIN)/python benchmarks/study_summary.py

clean-venv:
	rm -rf $(VENV)
