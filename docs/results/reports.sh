#!/usr/bin/env bash
# Rewrites the campaign's reports under docs/results/<report>/ from the committed run
# directories under docs/results/runs/ alone (see docs/results/README.md).
#
#   bash docs/results/reports.sh              # every report below
#   bash docs/results/reports.sh table1-paper-campaign
#   bash docs/results/reports.sh --list
#
# BBRL names the `bbrl` binary (default target/release/bbrl). Reports without committed
# run directories (table1-paper, table1-short, table2-short, table3-short,
# table3-paper-reach, table3-weight-scale-10) predate this and are kept as they are.
set -euo pipefail
cd "$(git rev-parse --show-toplevel)"

BBRL=${BBRL:-target/release/bbrl}

# report folder | results folder under docs/results/runs | table | options of `bbrl report`
REPORTS=(
  "table1-paper-campaign|results|table1|--budget paper --seeds 3 --methods bbrl_trpl,bbrl_ppo,ppo"
  "table2-short-campaign|results|table2|--budget short --seeds 1"
  "table3-paper-door-pick-peg|results|table3|--budget paper --seeds 1 --methods bbrl_trpl --tasks door-open,pick-place,peg-insert-side"
  "table3-pick-place-seeds|results|table3|--budget paper --seeds 2 --methods bbrl_trpl --tasks pick-place"
  "table3-weight-scale-1-initial-std-10|results-weight-scale-1-initial-std-10|table3|--configs configs/variants/weight-scale-1-initial-std-10 --budget paper --seeds 1 --methods bbrl_trpl --tasks reach"
  "table4-short-campaign|results|table4|--budget short --seeds 1 --methods bbrl_trpl,bbrl_ppo,ppo"
  "table4-trpl-bounds-x10|results-trpl-bounds-x10|table4|--configs configs/variants/trpl-bounds-x10 --budget paper --seeds 1 --methods bbrl_trpl"
  "table4-full-covariance|results-full-covariance|table4|--configs configs/variants/full-covariance --budget paper --seeds 1 --methods bbrl_trpl"
  "table4-primitive-tau-0.8|results-primitive-tau-0.8|table4|--configs configs/variants/primitive-tau-0.8 --budget paper --seeds 3 --methods bbrl_trpl,bbrl_ppo"
  "table5-short-campaign|results|table5|--budget short --seeds 1 --methods bbrl_trpl,bbrl_ppo,ppo"
  "table5-paper-campaign|results-paper|table5|--budget paper --seeds 3 --methods bbrl_trpl,bbrl_ppo"
  "table5-full-covariance|results-full-covariance|table5|--configs configs/variants/full-covariance --budget paper --seeds 3"
  "table6-short-campaign|results|table6|--budget short --seeds 1 --methods bbrl_trpl,bbrl_ppo,ppo"
  "table6-paper-campaign|results-paper|table6|--budget paper --seeds 3 --methods bbrl_trpl,bbrl_ppo"
  "table6-trpl-bounds-x10|results-trpl-bounds-x10|table6|--configs configs/variants/trpl-bounds-x10 --budget paper --seeds 1 --methods bbrl_trpl"
)

if [[ "${1:-}" == "--list" ]]; then
  printf '%s\n' "${REPORTS[@]}"
  exit 0
fi

for line in "${REPORTS[@]}"; do
  IFS='|' read -r report results table opts <<<"$line"
  [[ $# -gt 0 && "$report" != "$1" ]] && continue
  src="docs/results/runs/$results"
  [[ -d "$src/$table" ]] || { echo "reports: no committed runs in $src/$table" >&2; exit 1; }
  # The report is written beside the runs (so that it names their committed paths) and
  # then moved into docs/results/<report>/.
  # shellcheck disable=SC2086
  "$BBRL" report "$table" $opts --results "$src" >/dev/null
  mkdir -p "docs/results/$report"
  for f in report.md metrics.csv curves.png curves.svg aggregate.png aggregate.svg; do
    if [[ -f "$src/$table/$f" ]]; then
      mv "$src/$table/$f" "docs/results/$report/"
    fi
  done
  echo "reports: docs/results/$report from $src/$table"
done
