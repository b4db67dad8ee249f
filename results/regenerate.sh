#!/usr/bin/env bash
# Regenerate every committed result under results/ from scratch: run each campaign (finished runs are
# skipped, an interrupted one carries on with --resume), analyse it into results/<campaign>/ (removing
# whatever that analysis no longer writes), redo the wall-contact investigations of REPRODUCTION.md
# section 4 on the runs picked by their identity, and rewrite the claims table (results/claims.md,
# claims.csv and REPRODUCTION.md's generated blocks). About 5 h on 2 idle cores (each campaign's own file
# gives its cost). Run from the repository root with granwall installed (README):
#   bash results/regenerate.sh            # everything
#   bash results/regenerate.sh layered    # only the campaigns named (the claims table is always rewritten)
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
[ ${#campaigns[@]} -gt 0 ] || campaigns=(paper-small paper-small-stop tangential layered)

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
    "$granwall" analyze "runs/$name" -o "results/$name"
    prune "results/$name"
done

if [[ " ${campaigns[*]} " == *" paper-small "* ]]; then
    # the runs by their identity: the folder whose hash the campaign file gives, never a name pattern
    one() { "$python" -m granwall.study.pick campaigns/paper-small.yaml "$1"; }
    "$python" docs/investigations/wall_contacts.py compaction "$(one paper-small_v+0.1_dz0.3_dt0.000414)"
    "$python" docs/investigations/wall_contacts.py stop "$(one paper-small_v+0.01_dz0.3_dt0.000414)"
    mkdir -p results/wall-contacts   # the tables only; the investigations' run folders stay in runs/wall-contacts
    cp runs/wall-contacts/{compaction,stop}.{csv,md} results/wall-contacts/
fi

# the claims, from the committed tables only
"$python" -m granwall.study.claims results -o results/claims.md --update REPRODUCTION.md
