#!/usr/bin/env bash
# Makes the committed ns-3 replays of evaluated flights (tests/data/ns3/replay/SCENARIO/): each
# paper scenario evaluated on seeds 0-11 (shipped policy and the paper's baseline, no flown
# oracle; the asymmetric and two-FAP evaluations were made before evaluate had --methods, when
# those were its only methods), then the flights of the seeds given replayed in ns-3 3.44, 5 runs each.
#
# Usage: tools/ns3/replay_references.sh SCENARIO SEEDS     e.g. asymmetric 0-2
#   PYTHON: fgw-service's interpreter (default .venv/bin/python); WORK: where the evaluations
#   live (default /tmp/fgw-replay); the harness must be built (tools/ns3/build.sh).
# Resumable: the evaluation is made once, flights already replayed are not run again.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
python="${PYTHON:-$repo/.venv/bin/python}"
work="${WORK:-/tmp/fgw-replay}"
scenario="$1"
seeds="$2"
eval_dir="$work/$scenario"
case "$scenario" in  # the paper's baseline for the scenario (evaluate.scenario_baselines)
    asymmetric) baseline=equal_snr ;;
    moving_fap) baseline=midpoint ;;
    *) baseline=centroid ;;
esac
if [ ! -f "$eval_dir/flights.json.gz" ]; then
    "$python" -m fgw_service evaluate "$repo/configs/$scenario.yaml" --episodes 12 --seed 0 \
        --methods "policy,$baseline" --no-flown-oracle --quiet --out "$eval_dir"
fi
"$python" -m fgw_service replay "$eval_dir" --runs 5 --seeds "$seeds"
dest="$repo/tests/data/ns3/replay/$scenario"
mkdir -p "$dest"
gzip -n -c "$eval_dir/metrics.json" > "$dest/metrics.json.gz"
cp "$eval_dir/flights.json.gz" "$dest/"
cp "$eval_dir"/ns3/*_runs5.csv "$dest/"
cp "$eval_dir/ns3/report.json" "$eval_dir/ns3/report.md" "$dest/"
{
    echo "# made by tools/ns3/replay_references.sh $scenario $seeds ($(date -u +%Y-%m-%dT%H:%MZ)):"
    echo "fgw-service evaluate configs/$scenario.yaml --episodes 12 --seed 0" \
        "--methods policy,$baseline --no-flown-oracle --out DIR"
    echo "fgw-service replay DIR --runs 5 --seeds $seeds"
} > "$dest/commands.txt"
echo "wrote $dest"
