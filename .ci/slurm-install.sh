#!/usr/bin/env bash
# Install a single-machine Slurm (Debian/Ubuntu slurm-wlm + munge) for the
# `slurm`-marked tests.  Idempotent: does nothing when sbatch, slurmctld,
# slurmd and munged are already present.  Never fails CI: if installation is
# impossible it prints why and exits 0 (the tests then skip themselves).
set -u

slurm_version() {
    # `sbatch --version` needs a slurm.conf; ask the package manager instead.
    dpkg-query -W -f='${Version}' slurm-wlm 2>/dev/null || sbatch --version 2>/dev/null || echo "?"
}

have_all() {
    command -v sbatch >/dev/null 2>&1 &&
    command -v slurmctld >/dev/null 2>&1 &&
    command -v slurmd >/dev/null 2>&1 &&
    command -v munged >/dev/null 2>&1
}

skip() {
    echo "slurm-install: $*; Slurm tests will be skipped." >&2
    exit 0
}

if have_all; then
    echo "slurm-install: Slurm already installed (slurm-wlm $(slurm_version))."
    exit 0
fi

command -v apt-get >/dev/null 2>&1 || skip "apt-get not found (not a Debian-like system)"

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
        SUDO="sudo -n"
    else
        skip "not root and no password-less sudo"
    fi
fi

export DEBIAN_FRONTEND=noninteractive
APT_OPTS=(-y -qq -o Dpkg::Use-Pty=0 -o Dpkg::Options::=--force-confdef -o Dpkg::Options::=--force-confold)

$SUDO apt-get update -qq >/dev/null || skip "apt-get update failed"
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install "${APT_OPTS[@]}" \
    --no-install-recommends slurm-wlm munge >/dev/null \
    || skip "apt-get install slurm-wlm munge failed"

have_all || skip "packages installed but sbatch/slurmctld/slurmd/munged still missing"
echo "slurm-install: installed slurm-wlm $(slurm_version)."
exit 0
