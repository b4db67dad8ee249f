#!/usr/bin/env bash
# Regenerate every committed result under results/ from scratch: run each campaign (finished runs are
# skipped, an interrupted one carries on with --resume), analyse it into results/<campaign>/ (removing
# whatever that analysis no longer writes; `granwall analyze` also writes the claims decided on that
# campaign's runs, claims.md and claims.csv), redo the wall-contact investigations of REPRODUCTION.md
# section 4 and the radius study on the runs picked by their identity, and rewrite the claims table
# (results/claims.md, claims.csv and REPRODUCTION.md's generated blocks) from the committed tables.
# Run from the repository root with granwall installed (README):
#   bash results/regenerate.sh            # everything
#   bash results/regenerate.sh layered    # only the campaigns named (the claims table is always rewritten)
#
# What each costs on the 2-core development machine (from each campaign file's header; REPRODUCTION.md
# sections 5.1-5.4; `granwall check campaigns/<name>.yaml` estimates it on yours):
#   paper-small        R = 5 d, 7,500 grains: 2 packings, 12 moves: ~3.7 core-hours, ~1 h 50 min with -j 2
#   paper-small-stop   3 pours and 16 moves with and without a gradual stop: measured 46 min with -j 2 for the
#                      first nine runs, the second round ~45 min more for 1e-2 over 5 d and ~5 min per 0.1 x 1.6 d
#   tangential         4 pours of 2,000 grains (R = 3 d) and their moves: ~20 min on 2 idle cores
#   layered            2 layered pours (~5 and ~15 core-min) and ~2 core-min per move
#   paper-r10          R = 10 d, 50,000 grains: the packing 82 min on one core, +0.1 d/tau over 0.3 d 22 min;
#                      the other three moves ~19-61 core-min each by `granwall check` (~2 h with -j 2 in all,
#                      at most ~3 h; section 5.3)
#   radius             7 packings, R = 3-7 d, 23 min with -j 2 (run only: the radius study reads its folders)
#   claim8-r5          paper-small's packing and 2 moves again for their atom dumps, ~12 min (run only)
#   paper-states       R = 3 d, 1,350 grains: the paper's velocities for its durations (section 5.4), ~25-35 min
#                      per 1e3 tau on a loaded machine; +5e-4 over 1.6 d ~65 min, over 5.7 d ~2 core-hours
#   then the radius study (results/radius: radius.csv, claim8.csv, radius_trend.*), seconds, once radius,
#   paper-r10 and claim8-r5 have run.
#
# Not rerun here: the measured tables of docs/accuracy.md, docs/downward.md and docs/engines.md. Each names
# the revision and the command that produced it (accuracy.md: commit 2b7a7aa + diff, `granwall study
# accuracy campaigns/accuracy.yaml`; downward.md: commit 667d1bc, `granwall run campaigns/downward.yaml`;
# engines.md: commit 879c6f2, the six-run LAMMPS/LIGGGHTS campaign it describes).
set -euo pipefail
cd "$(dirname "$0")/.."
granwall=${GRANWALL:-granwall}
python=${PYTHON:-python}
campaigns=("$@")
[ ${#campaigns[@]} -gt 0 ] || campaigns=(paper-small paper-small-stop tangential layered paper-r10 radius claim8-r5 paper-states)
# campaigns whose runs only feed a study (their own analysis is not committed)
run_only=" radius claim8-r5 "

# Files of results/<name>/ that the analysis' index.json does not list (and that git does not ignore):
# outputs an earlier analysis wrote under other names (hash-named figures of runs since renamed).
prune() {
    "$python" - "$1" <<'EOF'
import json, subprocess, sys
from pathlib import Path
folder = Path(sys.argv[1])
keep = set(json.loads((folder / "index.json").read_text())["files"]) | {"index.json"}
for path in sorted(folder.iterdir()):
    ignored = subprocess.run(["git", "check-ignore", "-q", str(path)]).returncode == 0
    if path.is_file() and path.name not in keep and not ignored:
        print(f"removed {path} (no longer written by granwall analyze)")
        path.unlink()
EOF
}

for name in "${campaigns[@]}"; do
    "$granwall" run "campaigns/$name.yaml" -j 2 --resume
    if [[ "$run_only" != *" $name "* ]]; then
        "$granwall" analyze "runs/$name" -o "results/$name"
        prune "results/$name"
    fi
done

if [[ " ${campaigns[*]} " == *" paper-small "* ]]; then
    # the runs by their identity: the folder whose hash the campaign file gives, never a name pattern
    one() { "$python" -m granwall.study.pick campaigns/paper-small.yaml "$1"; }
    "$python" docs/investigations/wall_contacts.py compaction "$(one paper-small_v+0.1_dz0.3_dt0.000414)"
    "$python" docs/investigations/wall_contacts.py stop "$(one paper-small_v+0.01_dz0.3_dt0.000414)"
    mkdir -p results/wall-contacts   # the tables only; the investigations' run folders stay in runs/wall-contacts
    cp runs/wall-contacts/{compaction,stop}.{csv,md} results/wall-contacts/
fi

if [[ " ${campaigns[*]} " == *" radius "* || " ${campaigns[*]} " == *" paper-r10 "* || " ${campaigns[*]} " == *" claim8-r5 "* ]]; then
    # the radius trend and the claim-8 table, from the run folders of the three campaigns
    for name in radius paper-r10 claim8-r5; do
        [ -f "runs/$name/campaign.json" ] || { echo "the radius study needs runs/$name (bash $0 $name)" >&2; exit 1; }
    done
    "$python" -m granwall.study.radius runs/radius runs/paper-r10 --moves runs/paper-r10 runs/claim8-r5 \
        -o results/radius --update REPRODUCTION.md
fi

# the claims, from the committed tables only
"$python" -m granwall.study.claims results -o results/claims.md --update REPRODUCTION.md
