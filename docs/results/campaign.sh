#!/usr/bin/env bash
# The reproduction campaign, one step after the other (see docs/results/README.md).
#
#   bash docs/results/campaign.sh            # run every step that is not finished
#   bash docs/results/campaign.sh --list     # print the steps
#
# Each step is one `bbrl reproduce` command with its own results folder. `reproduce`
# skips finished runs (done.json) and resumes the others from their checkpoints, so the
# script can be stopped at any moment and started again, on another machine too. Every
# five minutes and after each step, every finished run directory is copied, without its
# checkpoint/ folder, to
# docs/results/runs/<results folder>/tableN/runs/... and committed (only those paths), so
# `bbrl report tableN --results docs/results/runs/<results folder> ...` can rewrite the
# reports from committed files alone. On a new machine, the committed finished runs are
# copied back into the results folder first, so they are not run again.
set -uo pipefail
cd "$(git rev-parse --show-toplevel)"

BBRL=${BBRL:-target/release/bbrl}

# results folder | table | options of `bbrl reproduce` (besides --results and --jobs;
# labels with spaces are given as task names)
STEPS=(
  "results-weight-scale-1-initial-std-10|table3|--configs configs/variants/weight-scale-1-initial-std-10 --budget paper --seeds 1 --methods bbrl_trpl --tasks reach"
  "results|table3|--budget paper --seeds 1 --methods bbrl_trpl --tasks door-open,pick-place,peg-insert-side"
  "results|table1|--budget paper --seeds 3 --methods bbrl_trpl,bbrl_ppo"
  "results|table4|--budget short --seeds 1 --methods bbrl_trpl,bbrl_ppo"
  "results|table5|--budget short --seeds 1 --methods bbrl_trpl,bbrl_ppo"
  "results|table3|--budget paper --seeds 2 --methods bbrl_trpl --tasks pick-place"
  "results|table6|--budget short --seeds 1 --methods bbrl_trpl,bbrl_ppo"
  "results|table2|--budget short --seeds 1 --methods bbrl_trpl --tasks box_pushing_temporal_sparse"
  "results-paper|table6|--budget paper --seeds 1 --methods bbrl_trpl,bbrl_ppo"
  # Paper-budget runs of tables 4-6 go to their own results folder: a run directory does
  # not name its budget, so `reproduce --budget paper` would count the short runs above,
  # in `results`, as finished (see the campaign log).
  # From here on: the short paper-budget runs of tables 5 and 6 (15-30 min each, each
  # committed when it finishes) come before the long box-pushing runs (about 2 h each,
  # kept only if they finish inside the working block); see the campaign log.
  "results-trpl-bounds-x10|table6|--configs configs/variants/trpl-bounds-x10 --budget paper --seeds 1 --methods bbrl_trpl"
  "results-paper|table5|--budget paper --seeds 1 --methods bbrl_trpl,bbrl_ppo"
  "results-paper|table6|--budget paper --seeds 3 --methods bbrl_trpl,bbrl_ppo"
  # Hopper jump with both trust-region bounds x10 (diagnostic; docs/results/README.md,
  # Table 4): about an hour on two cores.
  "results-trpl-bounds-x10|table4|--configs configs/variants/trpl-bounds-x10 --budget paper --seeds 1 --methods bbrl_trpl"
  # Beer pong with a full covariance (diagnostic; needs a binary that reads the
  # `covariance` row, built from e1a3ef3 or later): BBRL-PPO first (about 25 min), then
  # BBRL-TRPL (its full KL projection roughly doubles the iteration).
  "results-full-covariance|table5|--configs configs/variants/full-covariance --budget paper --seeds 1 --methods bbrl_ppo"
  "results-full-covariance|table5|--configs configs/variants/full-covariance --budget paper --seeds 1 --methods bbrl_trpl"
  "results-paper|table5|--budget paper --seeds 3 --methods bbrl_trpl,bbrl_ppo"
  # Seeds 1-2 of beer pong BBRL-PPO with a full covariance (about 6 min each on idle
  # cores), hopper jump with a full covariance (diagnostic), then seeds 1-2 of Table 6's
  # bounds-x10 variant.
  "results-full-covariance|table5|--configs configs/variants/full-covariance --budget paper --seeds 3 --methods bbrl_ppo"
  "results-full-covariance|table4|--configs configs/variants/full-covariance --budget paper --seeds 1 --methods bbrl_trpl"
  # Hopper jump with the primitive played over 0.8 s (needs a binary that reads the
  # `primitive_tau` row; about 30 min per run on two cores). The folder equals Table 4's
  # defaults since they took the row (a documented deviation), so its three seeds are
  # the Table 4 rows of the scoreboard.
  "results-primitive-tau-0.8|table4|--configs configs/variants/primitive-tau-0.8 --budget paper --seeds 1 --methods bbrl_trpl,bbrl_ppo"
  "results-primitive-tau-0.8|table4|--configs configs/variants/primitive-tau-0.8 --budget paper --seeds 3 --methods bbrl_trpl,bbrl_ppo"
  # Step-based PPO at the short budget on tables 4-6 (about 10 min each), then PPO and
  # NDP on Table 3's eight tasks (1e6 each, about 5 min per run): the step-based rows of
  # the scoreboard that have no run at all.
  "results|table4|--budget short --seeds 1 --methods ppo"
  "results|table5|--budget short --seeds 1 --methods ppo"
  "results|table6|--budget short --seeds 1 --methods ppo"
  # Step-based PPO on Table 1 at the paper budget, seed 0 (the paper's sparse-reacher
  # claim compares BBRL-TRPL with it; about 30-50 min per reward from the short runs).
  "results|table1|--budget paper --seeds 1 --methods ppo"
  "results|table3|--budget short --seeds 1 --methods ppo,ndp"
  # The literal 2 s primitive at the paper budget with the table's bounds (BBRL-TRPL was
  # stopped at 3e6 before; BBRL-PPO ran only the short budget).
  "results-literal-primitive-2s|table4|--configs configs/variants/literal-primitive-2s --budget paper --seeds 1 --methods bbrl_trpl,bbrl_ppo"
  "results-trpl-bounds-x10|table6|--configs configs/variants/trpl-bounds-x10 --budget paper --seeds 3 --methods bbrl_trpl"
  "results|table2|--budget short --seeds 1 --methods bbrl_trpl --tasks box_pushing_temporal_spatial_sparse"
  "results|table2|--budget short --seeds 1 --methods bbrl_ppo --tasks box_pushing_dense"
  "results|table2|--budget short --seeds 1 --methods bbrl_ppo --tasks box_pushing_temporal_sparse"
  "results|table2|--budget short --seeds 1 --methods bbrl_ppo --tasks box_pushing_temporal_spatial_sparse"
  "results-metaworld-2e7|table3|--configs configs/variants/metaworld-2e7 --budget paper --seeds 1 --methods bbrl_trpl --tasks pick-place"
  "results|table3|--budget paper --seeds 3 --methods bbrl_trpl --tasks pick-place"
  "results|table3|--budget paper --seeds 1 --methods bbrl_trpl --tasks reach,push,drawer-close,button-press,window-open"
)

if [[ "${1:-}" == "--list" ]]; then
  printf '%s\n' "${STEPS[@]}"
  exit 0
fi

# Copies the finished runs of one results folder into docs/results/runs/ and commits them.
export_runs() {
  local results=$1 table=$2
  local src="$results/$table/runs" dst="docs/results/runs/$results/$table/runs"
  [[ -d "$src" ]] || return 0
  local done_file run rel changed=()
  while IFS= read -r done_file; do
    run=$(dirname "$done_file")
    rel=${run#"$src"/}
    mkdir -p "$dst/$rel"
    # Everything but the checkpoint.
    find "$run" -maxdepth 1 -type f -exec cp -p {} "$dst/$rel/" \;
    changed+=("$dst/$rel")
  done < <(find "$src" -name done.json | sort)
  ((${#changed[@]})) || return 0
  git add -- "${changed[@]}"
  if ! git diff --cached --quiet -- "${changed[@]}"; then
    for _ in 1 2 3 4 5; do
      git commit -q -m "docs/results: finished runs of $results/$table" -- "${changed[@]}" && break
      sleep 5
    done
  fi
}

# Copies committed finished runs back into a results folder where that folder lacks them
# (a fresh clone), so `reproduce` counts them as done instead of running them again.
import_runs() {
  local results=$1 table=$2
  local src="docs/results/runs/$results/$table/runs" dst="$results/$table/runs"
  [[ -d "$src" ]] || return 0
  local done_file run rel
  while IFS= read -r done_file; do
    run=$(dirname "$done_file")
    rel=${run#"$src"/}
    [[ -f "$dst/$rel/done.json" ]] && continue
    mkdir -p "$dst/$rel"
    cp -p "$run"/* "$dst/$rel/"
    echo "campaign: imported the committed finished run $dst/$rel"
  done < <(find "$src" -name done.json | sort)
}

for line in "${STEPS[@]}"; do
  IFS='|' read -r results table opts <<<"$line"
  import_runs "$results" "$table"
  echo "campaign: $(date -u +%FT%TZ) start: $results $table $opts"
  # Each run is committed within minutes of finishing, not only at the end of its step.
  ( while sleep 300; do export_runs "$results" "$table"; done ) &
  exporter=$!
  # shellcheck disable=SC2086
  "$BBRL" reproduce "$table" $opts --results "$results" --jobs 1 \
    || echo "campaign: $(date -u +%FT%TZ) step failed or incomplete: $results $table"
  kill "$exporter" 2>/dev/null
  wait "$exporter" 2>/dev/null
  export_runs "$results" "$table"
  echo "campaign: $(date -u +%FT%TZ) end: $results $table"
done
