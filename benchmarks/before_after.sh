#!/usr/bin/env bash
# Two commits' speed measured in one session, alternately (two rounds), nothing else running:
# each commit's own peers benchmark (bench_peers.py: MPE2 and VMAS beside ours in the same
# process), bench_env.py (ParallelEnv rates and resets), bench_planners.py and
# bench_plants.py, and the default `uav-coop evaluate`, timed.
#
# Run from the repository root, in a venv with the bench extra and pyswarms
# (pip install torch==2.13.0 && pip install -e ".[bench]" pyswarms):
#     bash benchmarks/before_after.sh OLD_COMMIT NEW_COMMIT > benchmarks/results/latest.txt
# Each commit is checked out into a temporary worktree (removed at the end). With ONLY=peers
# in the environment only the peers benchmark runs (a few minutes instead of ~30); with
# ONLY=planners only each commit's bench_planners.py (a minute or two).
set -uo pipefail
here=$(pwd)
py=${PYTHON:-python}
tmp=$(mktemp -d)
trap 'git -C "$here" worktree remove --force "$tmp/old" >/dev/null 2>&1;
      git -C "$here" worktree remove --force "$tmp/new" >/dev/null 2>&1; rm -rf "$tmp"' EXIT
git worktree add -f --detach "$tmp/old" "$1" >/dev/null 2>&1
git worktree add -f --detach "$tmp/new" "$2" >/dev/null 2>&1
echo "before: $(git log -1 --format='%h %s' "$1" | cut -c1-80)"
echo "after:  $(git log -1 --format='%h %s' "$2" | cut -c1-80)"
echo "machine: $(nproc) cores,$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2), $($py --version 2>&1)"
cd "$tmp"
for tree in old new; do  # warm-up: each tree's numba cache
    PYTHONPATH=$tmp/$tree $py "$tmp/$tree/benchmarks/bench_env.py" --quick > /dev/null 2>&1
    PYTHONPATH=$tmp/$tree $py "$tmp/$tree/benchmarks/bench_planners.py" --quick > /dev/null 2>&1
done
for round in 1 2; do
    for tree in old new; do
        echo "=================== $tree, round $round"
        if [ "${ONLY:-}" = planners ]; then
            PYTHONPATH=$tmp/$tree $py "$tmp/$tree/benchmarks/bench_planners.py" --quick 2>&1
            continue
        fi
        PYTHONPATH=$tmp/$tree $py "$tmp/$tree/benchmarks/bench_peers.py" --repeats 3 --large 2>&1 \
            | grep "^|\|medians"
        [ "${ONLY:-}" = peers ] && continue
        echo "--- bench_env"
        PYTHONPATH=$tmp/$tree $py "$tmp/$tree/benchmarks/bench_env.py" 2>&1
        echo "--- bench_planners"
        PYTHONPATH=$tmp/$tree $py "$tmp/$tree/benchmarks/bench_planners.py" --quick 2>&1
        echo "--- bench_plants"
        PYTHONPATH=$tmp/$tree $py "$tmp/$tree/benchmarks/bench_plants.py" --quick 2>&1
        rm -rf "$tmp/evaluate"
        start=$(date +%s.%N)
        # The command line's module: uav_coop_cli.main, or uav_coop_env.cli before 1.0's tree.
        cli=uav_coop_cli.main; [ -d "$tmp/$tree/uav_coop_cli" ] || cli=uav_coop_env.cli
        PYTHONPATH=$tmp/$tree $py -m $cli evaluate --out "$tmp/evaluate" --no-plots \
            > /dev/null 2>&1
        rc=$?
        echo "--- default uav-coop evaluate: $(echo "$(date +%s.%N) - $start" | bc) s (exit $rc)"
    done
done
