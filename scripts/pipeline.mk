# The motion capture pipeline over a directory of trials, as GNU make rules.
#
#   make -f scripts/pipeline.mk -j "$(nproc)" -k DIR=session/
#
# Every trial in DIR (a file TRIAL.frames.h5, or a later stage's file when the
# trial starts there, e.g. an imported TRIAL.labels.h5) goes through
#
#   TRIAL.frames.h5 -> .c2d.h5 -> .m3d.h5 -> .labels.h5 -> .pose.h5 -> .bvh
#                                                  \-> .c3d
#
# one tool per arrow (mc-centroid, mc-triangulate, mc-label, mc-solve,
# mc-export). Settings come from DIR/pipeline.conf (scripts/pipeline.conf.example
# explains each), per session or per trial; the calibration and the subject
# model it names are prerequisites, so editing them (or the config) rebuilds
# what depends on them. Intermediate files are kept. With -k a failed trial
# does not stop the others, and the end of the run lists every trial that
# failed, at which stage, the tool's error message and its log.
#
# Goals: all (the default: exports), centroids, points, labels, pose, exports
# (each: every trial up to that stage, then the summary), subjects (the subject
# models the session's trials make from their points: MODEL = TRIAL.subject.yaml),
# report (the summary only), list (the trials found), paths and subject-paths
# (absolute trial paths, for scripts/slurm/submit). Variables on the command line: DIR (required),
# TRIALS (a subset: "trial01 trial03"), CONFIG, any setting of the config.
#
# Recipes run inside DIR with file names relative to it and the tools found
# through PATH, so each output's provenance (command_line, inputs, history)
# names the tool and the files but not where the session or the build lives:
# the same inputs give the same files wherever, and however (make -j, a SLURM
# job array: scripts/slurm/), they are processed. scripts/slurm/README.md lists
# what provenance each file keeps. File names must not contain spaces.

SHELL := /bin/bash
.SHELLFLAGS := -o pipefail -c
MAKEFLAGS += --no-builtin-rules --no-builtin-variables
.SUFFIXES:
.DELETE_ON_ERROR:
# Every file is kept, even those make only made on the way to another.
.SECONDARY:
.SECONDEXPANSION:

PIPELINE_MK := $(abspath $(lastword $(MAKEFILE_LIST)))
MC_ROOT := $(patsubst %/scripts/pipeline.mk,%,$(PIPELINE_MK))

ifneq ($(filter environment%,$(origin DIR)),)
$(error DIR comes from the environment ($(DIR)); give it on the command line: make -f scripts/pipeline.mk DIR=session/)
endif
ifeq ($(strip $(DIR)),)
$(error DIR is not set: name the session directory, e.g. make -f scripts/pipeline.mk -j4 -k DIR=session/)
endif
override DIR := $(patsubst %/,%,$(DIR))
ifeq ($(DIR),)
override DIR := /
endif
ifeq ($(wildcard $(DIR)/.),)
$(error DIR=$(DIR): no such directory; name the directory that holds the trials (TRIAL.frames.h5, ...))
endif

# ---- Settings (defaults; DIR/pipeline.conf overrides them, the command line
# overrides both). Plain '=' on purpose: the environment does not leak in.
BIN = $(MC_ROOT)/build/bin
THREADS = 1
CALIB =
MODEL =
CENTROID_ARGS =
TRIANGULATE_ARGS =
LABEL_ARGS =
SOLVE_ARGS =
BVH_ARGS =
C3D_ARGS =
EXPORTS = bvh c3d
LOG_DIR = logs
# A new subject (tools/mc-calibrate/README.md, "From unlabeled points"):
# with MODEL = TRIAL.subject.yaml and no such file, it is made from TRIAL's
# unlabeled points and this template (and marker set) first.
SUBJECT_TEMPLATE =
SUBJECT_MARKERS =
SUBJECT_ARGS =

CONFIG = $(DIR)/pipeline.conf
ifeq ($(origin CONFIG),command line)
ifeq ($(wildcard $(CONFIG)),)
$(error CONFIG=$(CONFIG): no such file; give an existing config (scripts/pipeline.conf.example explains the settings) or leave CONFIG out to use DIR/pipeline.conf)
endif
endif
-include $(CONFIG)
CONFIG_DEP := $(wildcard $(CONFIG))

# ---- Helpers.
# $(call setting,TRIAL,NAME): TRIAL.NAME when the config sets it, else NAME.
setting = $(if $(filter undefined,$(origin $(1).$(2))),$($(2)),$($(1).$(2)))
# A path from the config, as make sees it (relative ones are relative to DIR).
in_dir = $(if $(filter /%,$(1)),$(1),$(DIR)/$(1))
# A trial's config paths as the tool sees it (it runs in DIR): as written.
calib_of = $(call setting,$(1),CALIB)
model_of = $(call setting,$(1),MODEL)
log_dir := $(call in_dir,$(LOG_DIR))
tool_dir := $(abspath $(BIN))

STAGE_EXTS := frames c2d m3d labels pose
stage_rank.frames := 0
stage_rank.c2d := 1
stage_rank.m3d := 2
stage_rank.labels := 3
stage_rank.pose := 4

found_trials := $(sort $(foreach e,$(STAGE_EXTS),\
  $(patsubst $(DIR)/%.$(e).h5,%,$(wildcard $(DIR)/*.$(e).h5))))
TRIALS = $(found_trials)
missing_trials := $(filter-out $(found_trials),$(TRIALS))
# The subject models that the session's trials are labeled with and that one of
# its trials makes from its own points (MODEL = CALIB_TRIAL.subject.yaml; the
# rule below): every trial's MODEL, not only TRIALS', since a chunk of a SLURM
# array may not hold the calibration trial.
subject_models := $(sort $(filter $(foreach t,$(found_trials),$(DIR)/$(t).subject.yaml),\
  $(foreach t,$(found_trials),$(call in_dir,$(call model_of,$(t))))))
ifneq ($(missing_trials),)
$(error TRIALS names $(missing_trials), but $(DIR) has no TRIAL.frames.h5 (or later stage file) for it)
endif

# The earliest stage file a trial has: where its processing starts.
source_of = $(firstword $(foreach e,$(STAGE_EXTS),$(if $(wildcard $(DIR)/$(1).$(e).h5),$(e))))
source_rank = $(stage_rank.$(call source_of,$(1)))
# The stage ranks after a trial's source: the stages the pipeline runs for it.
ranks_after.0 := 1 2 3 4
ranks_after.1 := 2 3 4
ranks_after.2 := 3 4
ranks_after.3 := 4
ranks_after.4 :=
ranks_above = $(ranks_after.$(call source_rank,$(1)))
made = $(filter $(stage_rank.$(2)),$(call ranks_above,$(1)))
# The file of stage $(2) of trial $(1), if the pipeline makes it.
stage_file = $(if $(call made,$(1),$(2)),$(DIR)/$(1).$(2).h5)
export_files = $(foreach x,$(EXPORTS),$(call export_file,$(1),$(x)))
# BVH from the pose, C3D from the labels (mc-export's choices).
export_input.bvh := pose
export_input.c3d := labels
export_file = $(if $(or $(call made,$(1),$(export_input.$(2))),$(filter $(call source_of,$(1)),$(export_input.$(2)))),$(DIR)/$(1).$(2))

goal_files.centroids = $(call stage_file,$(1),c2d)
goal_files.points = $(call stage_file,$(1),m3d)
goal_files.labels = $(call stage_file,$(1),labels)
goal_files.pose = $(call stage_file,$(1),pose)
goal_files.exports = $(call stage_file,$(1),pose) $(call export_files,$(1))
goal_files.subjects = $(filter $(DIR)/$(1).subject.yaml,$(subject_models))
GOALS := subjects centroids points labels pose exports

# ---- Goals: the real work in a sub-make (so that -k, -j and the jobserver
# apply to it), then the summary, then the sub-make's status.
.DEFAULT_GOAL := all
.PHONY: all report list paths subject-paths $(GOALS) $(addprefix build-,$(GOALS)) $(addprefix report-,$(GOALS))
all: exports

$(GOALS):
	@$(MAKE) -f $(PIPELINE_MK) --no-print-directory -s build-$@; status=$$?; \
	$(MAKE) -f $(PIPELINE_MK) --no-print-directory -s report-$@; exit $$status

$(foreach g,$(GOALS),$(eval build-$(g): $$(foreach t,$$(TRIALS),$$(call goal_files.$(g),$$(t)))))

report: report-exports

# One line per trial that is not done: FAILED (stage, the tool's message, its
# log) or not made; then the counts. The trials and the files each goal needs
# go through a temporary file (a session of thousands of trials would not fit
# on one shell command line).
define newline


endef
$(addprefix report-,$(GOALS)): report-%:
	$(eval report_list := $(shell mktemp))
	$(file >$(report_list),$(foreach t,$(TRIALS),$(t) $(call goal_files.$*,$(t))$(newline)))
	@done=0; failed=0; other=0; \
	while read -r trial files; do \
	  [[ -n $$trial ]] || continue; \
	  missing=""; for f in $$files; do [[ -e $$f ]] || missing="$$missing $${f##*/}"; done; \
	  marks=$$(ls $(log_dir)/$$trial.*.failed 2>/dev/null); \
	  if [[ -z $$missing ]]; then done=$$((done + 1)); \
	  elif [[ -n $$marks ]]; then failed=$$((failed + 1)); \
	    for m in $$marks; do echo "FAILED $$trial: $$(head -n 1 $$m)"; tail -n +2 $$m | sed 's/^/    /'; done; \
	  else other=$$((other + 1)); \
	    echo "not made $$trial: missing$$missing (not run yet, or make stopped before it: run make again)"; fi; \
	done <$(report_list); rm -f $(report_list); \
	echo "$(DIR): $(words $(TRIALS)) trial(s) up to '$*': $$done done, $$failed failed, $$other not made"; \
	if ((failed > 0)); then echo "  (logs of every stage: $(log_dir)/TRIAL.STAGE.log)"; fi

list:
	@$(foreach t,$(TRIALS),echo "$(t) (from $(t).$(call source_of,$(t)).h5)";) true

# The trials as absolute paths without the stage suffix (a SLURM trial list).
paths:
	@$(foreach t,$(TRIALS),echo "$(abspath $(DIR)/$(t))";) true

# The trials that make a subject model the session needs (the `subjects` goal's
# trials), as absolute paths: scripts/slurm/submit makes those models first.
subject-paths:
	@$(foreach m,$(subject_models),echo "$(abspath $(m:.subject.yaml=))";) true

# ---- One stage of one trial: $(call stage,NAME,COMMAND). COMMAND runs in DIR
# with the tools on PATH; its stdout and stderr go to LOG_DIR/TRIAL.NAME.log.
# On failure LOG_DIR/TRIAL.NAME.failed says what failed and why (the report
# reads it), the recipe fails, and make removes any target (.DELETE_ON_ERROR;
# the tools themselves never leave a half-written file under the final name).
# A stage that runs again clears its own failure and those of the stages
# after it (they run again too, or not at all).
stages_from.centroid := centroid triangulate label solve bvh c3d
stages_from.triangulate := triangulate label solve bvh c3d
stages_from.label := label solve bvh c3d
stages_from.solve := solve bvh
stages_from.bvh := bvh
stages_from.c3d := c3d
stages_from.subject := subject
define stage
@mkdir -p $(log_dir)
@rm -f $(foreach x,$(stages_from.$(1)),$(log_dir)/$*.$(x).failed)
@echo "[$*] $(strip $(2))"
@if [[ ! -x $(tool_dir)/$(firstword $(2)) ]]; then \
  echo "$(1) ($(firstword $(2))): $(tool_dir)/$(firstword $(2)) does not exist; build it, or set BIN in $(CONFIG) (now $(BIN))" \
    | tee $(log_dir)/$*.$(1).failed >&2; exit 1; fi
@if (cd $(DIR) && PATH=$(tool_dir):$$PATH && $(2)) >$(log_dir)/$*.$(1).log 2>&1; then :; else \
  status=$$?; \
  { echo "$(1) ($(firstword $(2)), exit status $$status), log $(log_dir)/$*.$(1).log"; \
    reason=$$(grep -iE 'error|fail|cannot|no such' $(log_dir)/$*.$(1).log | tail -n 3); \
    if [[ -z $$reason ]]; then reason=$$(tail -n 3 $(log_dir)/$*.$(1).log); fi; \
    echo "$$reason"; } >$(log_dir)/$*.$(1).failed; \
  echo "FAILED [$*] $(1): $$(tail -n +2 $(log_dir)/$*.$(1).failed | tail -n 1)" >&2; \
  exit $$status; fi
endef

threads = --threads $(THREADS)

$(DIR)/%.c2d.h5: $(DIR)/%.frames.h5 $(CONFIG_DEP)
	$(call stage,centroid,mc-centroid $*.frames.h5 -o $*.c2d.h5 $(threads) $(call setting,$*,CENTROID_ARGS))

$(DIR)/%.m3d.h5: $(DIR)/%.c2d.h5 $$(if $$(call calib_of,$$*),$$(call in_dir,$$(call calib_of,$$*))) $(CONFIG_DEP)
	$(call stage,triangulate,mc-triangulate $*.c2d.h5 -o $*.m3d.h5 $(threads) $(if $(call calib_of,$*),--calibration $(call calib_of,$*)) $(call setting,$*,TRIANGULATE_ARGS))

$(DIR)/%.labels.h5: $(DIR)/%.m3d.h5 $$(if $$(call model_of,$$*),$$(call in_dir,$$(call model_of,$$*))) $(CONFIG_DEP)
	@if [[ -z "$(call model_of,$*)" ]]; then mkdir -p $(log_dir); \
	  rm -f $(foreach x,$(stages_from.label),$(log_dir)/$*.$(x).failed); \
	  echo "label: no subject model: set MODEL = SUBJECT.yaml in $(CONFIG) (or $*.MODEL for this trial)" \
	    | tee $(log_dir)/$*.label.failed >&2; exit 1; fi
	$(call stage,label,mc-label $*.m3d.h5 --model $(call model_of,$*) -o $*.labels.h5 $(threads) $(call setting,$*,LABEL_ARGS))

# The subject from the calibration trial's unlabeled points (MODEL =
# TRIAL.subject.yaml): mc-calibrate subject --points, the labels of that
# trial made again by the labels rule with the model found.
$(DIR)/%.subject.yaml: $(DIR)/%.m3d.h5 $$(if $$(SUBJECT_TEMPLATE),$$(call in_dir,$$(SUBJECT_TEMPLATE))) $(CONFIG_DEP)
	@if [[ -z "$(SUBJECT_TEMPLATE)" ]]; then mkdir -p $(log_dir); \
	  echo "subject: $*.subject.yaml is absent: set SUBJECT_TEMPLATE = TEMPLATE.yaml (and SUBJECT_MARKERS) in $(CONFIG) to make it from $*'s points" \
	    | tee $(log_dir)/$*.subject.failed >&2; exit 1; fi
	$(call stage,subject,mc-calibrate subject $(SUBJECT_TEMPLATE) $(if $(SUBJECT_MARKERS),--markers $(SUBJECT_MARKERS)) --points $*.m3d.h5 -o $*.subject.yaml --report-out $*.subject.json $(threads) $(SUBJECT_ARGS))

$(DIR)/%.pose.h5: $(DIR)/%.labels.h5 $(CONFIG_DEP)
	$(call stage,solve,mc-solve $*.labels.h5 -o $*.pose.h5 $(threads) $(call setting,$*,SOLVE_ARGS))

$(DIR)/%.bvh: $(DIR)/%.pose.h5 $(CONFIG_DEP)
	$(call stage,bvh,mc-export $*.pose.h5 -o $*.bvh $(threads) $(call setting,$*,BVH_ARGS))

$(DIR)/%.c3d: $(DIR)/%.labels.h5 $(CONFIG_DEP)
	$(call stage,c3d,mc-export $*.labels.h5 -o $*.c3d $(threads) $(call setting,$*,C3D_ARGS))

# ---- Reports: TRIAL.report.html (mc-report) from every stage file of the
# trial (the one it starts from and those the pipeline makes), then
# DIR/index.html linking each with one line of figures:
#   make -f scripts/pipeline.mk -j4 -k DIR=session/ reports
# With -k a trial whose report fails is left out of the index; the run still
# fails. Not part of `all`: the tool needs node and npm to build.
report_inputs = $(DIR)/$(1).$(call source_of,$(1)).h5 $(foreach e,c2d m3d labels pose,$(call stage_file,$(1),$(e)))
.PHONY: reports build-reports
reports:
	@$(MAKE) -f $(PIPELINE_MK) --no-print-directory -s build-reports; status=$$?; \
	$(MAKE) -f $(PIPELINE_MK) --no-print-directory -s $(DIR)/index.html; exit $$status
build-reports: $(foreach t,$(TRIALS),$(DIR)/$(t).report.html)

$(DIR)/%.report.html: $$(call report_inputs,$$*) $(CONFIG_DEP)
	$(call stage,report,mc-report $(notdir $(call report_inputs,$*)) -o $*.report.html)

# The index lists the reports that exist (a failed trial's is absent).
$(DIR)/index.html: $(wildcard $(foreach t,$(TRIALS),$(DIR)/$(t).report.html))
	@if [[ -z "$(notdir $^)" ]]; then echo "index: no TRIAL.report.html in $(DIR) to list" >&2; exit 1; fi
	@echo "[index] mc-report --index -o index.html ($(words $^) reports)"
	@cd $(DIR) && PATH=$(tool_dir):$$PATH mc-report -q --index --title "Trials in $(notdir $(abspath $(DIR)))" \
	  -o index.html $(notdir $^)
