# mjcrowd — one entry point for users and CI. `make help` lists the targets.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
PY := $(BIN)/python
OUT ?= outputs
WORKERS ?= 2
# Extra flags for every run of make eval, e.g. EVAL_ARGS="--numerics fast".
EVAL_ARGS ?=

.PHONY: help install test eval eval-all ladder bench train train-sarl train-rgl train-unicycle-h10 train-unicycle-h5 train-perception-h10 train-perception-h5 finetune finetune-mujoco-h10 finetune-kd-mujoco-h10 finetune-real-h5 finetune-footprint \
	video clean

help:
	@echo "make install   create $(VENV) and install mjcrowd with its pinned dependencies (and Ray, for sweeps)"
	@echo "make test      run the test suite (installs first if needed)"
	@echo "make eval      the headline table: ORCA and each variant's holonomic checkpoint, 5 and 10 humans, 500 test cases,"
	@echo "               holonomic, MuJoCo and the real rung: report, gap, video, figures -> $(OUT)/"
	@echo "make eval-all  make eval and every other shipped checkpoint in both worlds (Tables I and II) -> $(OUT)/eval/"
	@echo "make ladder    the sim-to-real ladder for ORCA and every shipped checkpoint, 5 and 10 humans -> $(OUT)/ladder/"
	@echo "make bench     throughput benchmarks (prints steps/s)"
	@echo "make video     an example MuJoCo-world video (off-screen) and the paper-style figures"
	@echo "make train     train SH-SACGNN at 5 humans (paper schedule); ARGS='--resume' etc. pass through"
	@echo "make finetune  fine-tune that run in the MuJoCo world (FROM=runs/.../latest.pt)"
	@echo "make finetune-mujoco-h10 / finetune-real-h5  fine-tune a shipped SH-SACGNN in MuJoCo at 10 humans / on the real rung at 5 (SEED=0)"
	@echo "make finetune-kd-mujoco-h10  the kinodynamic variant sh-sacgnn-kd with finetune-mujoco-h10's recipe (SEED=0)"
	@echo "make finetune-footprint  fine-tune a shipped holonomic checkpoint at the chassis's 0.422 m radius (VARIANT=sacgnn HUMANS=5)"
	@echo "make train-unicycle-h10  train SH-SACGNN from scratch on the unicycle rung at 10 humans (6,000 RL episodes; SEED=0)"
	@echo "make train-unicycle-h5   the same at 5 humans (sh-sacgnn_h5_unicycle.pt; SEED=0)"
	@echo "make train-perception-h10  run Y's recipe with real's delays and perception on the unicycle world (run Z; -h5 too; SEED=0)"
	@echo "make train-sarl / train-rgl  CrowdNav's SARL / RGL, HUMANS=5 (or 10), reduced budget (VALUE_BUDGET)"

$(BIN)/activate:
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

# The stamp re-runs the install when pyproject.toml changes.
$(VENV)/.installed: pyproject.toml | $(BIN)/activate
	# torch==2.13.0 resolves to the local CPU build on the project's machines.
	$(PY) -m pip install --quiet -e ".[test,sweep]"
	touch $@

install: $(VENV)/.installed

test: install
	$(PY) -m pytest tests

# The headline table with nothing trained locally (README "Results"): ORCA and
# each variant's holonomic checkpoint (training/checkpoints/manifest.json) at
# 5 and 10 humans, each at its deploy rule on the 500 test cases: a gap
# (holonomic and MuJoCo), and an eval on the `real` rung (mjcrowd.rungs) on the
# first REAL_CASES test cases (100 for make eval, to keep it a first command:
# a real-rung step costs about 2.5 MuJoCo steps); then an example video and
# the figures, then the report (report.md with the headline table, gap.png and
# the results page index.html, which shows the videos and figures).
# make eval-all plays `real` on all 500 cases (into other folders) and adds
# the gap of every other shipped checkpoint (Tables I and II, docs/results.md)
# into the same folder: runs already there resume.
EVAL_FLAGS = --split test --workers $(WORKERS) $(EVAL_ARGS)
eval: EVAL_SET := headline
eval: REAL_CASES := 100
eval-all: EVAL_SET := all
eval-all: REAL_CASES := 500
eval eval-all: install
	for humans in 5 10; do \
		$(BIN)/mjcrowd gap --policy orca --safety-space 0 --humans $$humans --cases 500 $(EVAL_FLAGS) \
			--out $(OUT)/eval/orca_h$$humans || exit 1; \
		$(BIN)/mjcrowd eval --policy orca --safety-space 0 --humans $$humans --rung real --cases $(REAL_CASES) \
			$(EVAL_FLAGS) --out $(OUT)/eval/orca_h$${humans}_real$(REAL_CASES) || exit 1; \
	done
	$(PY) -m mjcrowd.policies.shipped | while read variant humans world; do \
		if [ "$$world" = holonomic ]; then \
			$(BIN)/mjcrowd gap --policy $$variant --humans $$humans --trained-world $$world --cases 500 $(EVAL_FLAGS) \
				--out $(OUT)/eval/$${variant}_h$${humans} || exit 1; \
			$(BIN)/mjcrowd eval --policy $$variant --humans $$humans --rung real --cases $(REAL_CASES) \
				$(EVAL_FLAGS) --out $(OUT)/eval/$${variant}_h$${humans}_real$(REAL_CASES) || exit 1; \
		elif [ "$(EVAL_SET)" = all ]; then \
			$(BIN)/mjcrowd gap --policy $$variant --humans $$humans --trained-world $$world --cases 500 $(EVAL_FLAGS) \
				--out $(OUT)/eval/$${variant}_h$${humans}_trained-$$world || exit 1; \
		fi; \
	done
	$(MAKE) --no-print-directory video MEDIA=$(OUT)/eval
	$(BIN)/mjcrowd report --dir $(OUT)/eval --html

# The sim-to-real ladder (mjcrowd.rungs): ORCA and every shipped checkpoint,
# every rung on the same test cases, at 5 and 10 humans; then the ladder
# tables and ladder.png (report.md) and the results page (index.html).
# LADDER_CASES=3 for a quick check.
LADDER_CASES ?= 500
LADDER_ARGS ?=
ladder: install
	for humans in 5 10; do \
		$(BIN)/mjcrowd ladder --policy orca --safety-space 0 --humans $$humans --cases $(LADDER_CASES) --split test \
			--workers $(WORKERS) $(LADDER_ARGS) --out $(OUT)/ladder/orca_h$$humans || exit 1; \
	done
	$(PY) -m mjcrowd.policies.shipped | while read variant humans world; do \
		suffix=$$( [ "$$world" = holonomic ] || echo "_trained-$$world" ); \
		$(BIN)/mjcrowd ladder --policy $$variant --humans $$humans --trained-world $$world --cases $(LADDER_CASES) \
			--split test --workers $(WORKERS) $(LADDER_ARGS) --out $(OUT)/ladder/$${variant}_h$${humans}$$suffix || exit 1; \
	done
	$(BIN)/mjcrowd report --dir $(OUT)/ladder --html

bench: install
	$(PY) benchmarks/env_throughput.py
	$(PY) benchmarks/train_speed.py --humans 5
	$(PY) benchmarks/policy_latency.py
	$(PY) benchmarks/mujoco_throughput.py
	$(PY) benchmarks/render_fps.py
	$(PY) benchmarks/perception.py
	$(PY) benchmarks/rung_speed.py
	$(PY) benchmarks/tick_kernels.py --mujoco

# Videos of test case 3 in the MuJoCo world, and the paper's figures
# (Figs. 4-6) for every shipped 5-human policy, one set per world, under
# $(MEDIA)/video and $(MEDIA)/figures (make eval: $(OUT)/eval, so its
# results page, index.html, shows them).
FIGURE_POLICIES := orca sacgnn h-sacgnn sh-sacgnn sh-sacgnn@mujoco
MEDIA ?= $(OUT)
video: install
	$(BIN)/mjcrowd video --policy sh-sacgnn --case 3 --humans 5 --world mujoco --camera top_down \
		--out $(MEDIA)/video/sh-sacgnn_mujoco_h5_case3_top_down.mp4
	$(BIN)/mjcrowd video --policy sh-sacgnn --trained-world mujoco --case 3 --humans 5 --world mujoco \
		--camera top_down --out $(MEDIA)/video/sh-sacgnn-tuned_mujoco_h5_case3_top_down.mp4
	$(BIN)/mjcrowd video --policy orca --case 3 --humans 5 --world mujoco --camera chase \
		--out $(MEDIA)/video/orca_mujoco_h5_case3_chase.mp4
	$(BIN)/mjcrowd plot --policies $(FIGURE_POLICIES) --case 3 --humans 5 --world holonomic \
		--out $(MEDIA)/figures/holonomic_case3
	$(BIN)/mjcrowd plot --policies $(FIGURE_POLICIES) --case 3 --humans 5 --world mujoco \
		--out $(MEDIA)/figures/mujoco_case3

# Overrides from the command line: make train ARGS="--n-humans 10 --seed 1"
train: install
	$(PY) -m training.train --variant sh-sacgnn --n-humans 5 $(ARGS)

# CrowdNav's value-based baselines (training/value_train.py): ORCA imitation,
# then value-based RL. The default budget is CrowdNav's schedule with a quarter
# of its gradient batches per episode and 15 imitation epochs (of 50), sized for
# about an hour per run on one core; VALUE_BUDGET="" runs CrowdNav's full one
# (10k episodes x 100 batches, several hours). make train-rgl HUMANS=10 ARGS="--resume"
HUMANS ?= 5
VALUE_BUDGET ?= --il-epochs 15 --rl-episodes 10000 --batches-per-episode 25 --val-interval 500
train-sarl: install
	$(PY) -m training.value_train --variant sarl --n-humans $(HUMANS) $(VALUE_BUDGET) $(ARGS)

train-rgl: install
	$(PY) -m training.value_train --variant rgl --n-humans $(HUMANS) $(VALUE_BUDGET) $(ARGS)

# Physics-aware fine-tuning: SAC continues in the MuJoCo world from a holonomic
# run's latest.pt (the run's critics are needed; best.pt has none).
FROM ?= runs/sh-sacgnn_h5_seed0/latest.pt
finetune: install
	$(PY) -m training.train --variant sh-sacgnn --n-humans 5 --world mujoco --init-from $(FROM) \
		--rl-episodes 1500 --learning-starts 4000 --lr 1e-4 --val-interval 250 --log-interval 50 $(ARGS)

# Fine-tuning recipes from a shipped checkpoint (no critics): fresh critics and
# the selection network first regress the loaded policy's own returns (150
# episodes), then learn by TD. Resumable: ARGS=--resume. SEED=1 etc.
#   make finetune-mujoco-h10   SH-SACGNN, 10 humans, MuJoCo (0.3 m), from sh-sacgnn_h10.pt: after 2,000
#                              value-only updates, full SAC with the encoder frozen and the actor anchored
#                              to the loaded one (beta = 0.1; free SAC collapses: docs/experiments/fine-tuning.md), SAC's entropy
#                              weight 0.01 (run O), judged by the mean action (its deploy rule)
#   make finetune-real-h5      SH-SACGNN, 5 humans, `real` rung, from sh-sacgnn_h5_mujoco.pt (it validated
#                              better there than the holonomic runs): the value networks alone
#   make finetune-footprint    VARIANT (sacgnn, sh-sacgnn) at HUMANS, from VARIANT_hHUMANS.pt, in the kinematic
#                              world at the chassis's 0.422 m radius (`holonomic+footprint`): full SAC, as the
#                              kinematic world is where SAC trained these policies (runs Q and M, docs/checkpoints.md)
SEED ?= 0
VALUE_PRETRAIN := --value-pretrain-episodes 150 --value-pretrain-epochs 20 --lr 1e-4 --log-interval 50 \
	--threads 1 --seed $(SEED)
finetune-mujoco-h10: install
	$(PY) -m training.train --variant sh-sacgnn --n-humans 10 --world mujoco --rl-episodes 1200 \
		--init-from training/checkpoints/sh-sacgnn_h10.pt $(VALUE_PRETRAIN) --critic-warmup 2000 \
		--freeze-encoder --actor-anchor 0.1 --alpha 0.01 --updates-per-step 0.125 --val-interval 200 --val-rule mean $(ARGS)

# The kinodynamic variant (issue 25, item 5): O's recipe with the heading and the last turn in the hidden input,
# its new inputs' weights starting at 0 so that it starts as sh-sacgnn_h10.pt (docs/experiments/kinodynamic-variant.md).
finetune-kd-mujoco-h10: install
	$(PY) -m training.train --variant sh-sacgnn-kd --n-humans 10 --world mujoco --rl-episodes 1200 \
		--init-from training/checkpoints/sh-sacgnn_h10.pt $(VALUE_PRETRAIN) --critic-warmup 2000 \
		--freeze-encoder --actor-anchor 0.1 --alpha 0.01 --updates-per-step 0.125 --val-interval 200 --val-rule mean $(ARGS)

# SH-SACGNN trained from scratch where the turning is (issue 25, item 1): the paper's imitation warm start and SAC
# on the `unicycle` rung (the tracking layer, the 0.422 m footprint), with 6,000 RL episodes (the paper's 15,000 cut
# to fit a session), at 10 or 5 humans (the target's number); shipped as sh-sacgnn_h10_unicycle.pt
# (docs/experiments/from-scratch-unicycle.md) and sh-sacgnn_h5_unicycle.pt, whose run was stopped at 4,321 of the
# 6,000 episodes, its best.pt being episode 4,000's (docs/experiments/from-scratch-unicycle-h5.md).
train-unicycle-h10 train-unicycle-h5: train-unicycle-h%: install
	$(PY) -m training.train --variant sh-sacgnn --n-humans $* --rung unicycle --rl-episodes 6000 --val-interval 500 \
		--keep-validated --threads 1 --seed $(SEED) $(ARGS)

# Run Y's recipe with real's delays and perception on the unicycle world (run Z).
train-perception-h10 train-perception-h5: train-perception-h%: install
	$(PY) -m training.train --variant sh-sacgnn --n-humans $* --rung unicycle+delay+perception --rl-episodes 6000 \
		--val-interval 500 --keep-validated --threads 1 --seed $(SEED) $(ARGS)

finetune-real-h5: install
	$(PY) -m training.train --variant sh-sacgnn --n-humans 5 --rung real --rl-episodes 450 \
		--init-from training/checkpoints/sh-sacgnn_h5_mujoco.pt $(VALUE_PRETRAIN) --values-only \
		--updates-per-step 0.5 --val-interval 150 $(ARGS)

VARIANT ?= sacgnn
finetune-footprint: install
	$(PY) -m training.train --variant $(VARIANT) --n-humans $(HUMANS) --rung holonomic+footprint --rl-episodes 2000 \
		--init-from training/checkpoints/$(VARIANT)_h$(HUMANS).pt $(VALUE_PRETRAIN) --critic-warmup 2000 \
		--updates-per-step 0.125 --val-interval 250 --val-rule mean $(ARGS)

clean:
	rm -rf $(OUT) .pytest_cache
