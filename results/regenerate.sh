#!/usr/bin/env bash
# Regenerate every committed result under results/ from scratch: run each campaign (finished runs are
# skipped, an interrupted one carries on with --resume), analyse it into results/<campaign>/, and redo the
# wall-contact investigations of REPRODUCTION.md section 4. About 5 h on 2 idle cores (each campaign's own
# file gives its cost). Run from the repository root with granwall installed (README):
#   bash results/regenerate.sh            # everything
#   bash results/regenerate.sh layered    # only the campaigns named
set -euo pipefail
cd "$(dirname "$0")/.."
granwall=${GRANWALL:-granwall}
python=${PYTHON:-python}
campaigns=("$@")
[ ${#campaigns[@]} -gt 0 ] || campaigns=(paper-small paper-small-stop tangential layered)

for name in "${campaigns[@]}"; do
    "$granwall" run "campaigns/$name.yaml" -j 2 --resume
    "$granwall" analyze "runs/$name" -o "results/$name"
done

if [[ " ${campaigns[*]} " == *" paper-small "* ]]; then
    one() { ls -d runs/paper-small/"$1"-* | head -n 1; }
    "$python" docs/investigations/wall_contacts.py compaction "$(one 'paper-small_v+0.1_dz0.3_dt0.000414')"
    "$python" docs/investigations/wall_contacts.py stop "$(one 'paper-small_v+0.01_dz0.3_dt0.000414')"
    mkdir -p results/wall-contacts   # the tables only; the investigations' run folders stay in runs/wall-contacts
    cp runs/wall-contacts/{compaction,stop}.{csv,md} results/wall-contacts/
fi
