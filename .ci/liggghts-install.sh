#!/usr/bin/env bash
# Install LIGGGHTS (Debian's `liggghts`, 3.8.0 with OpenMPI) for tests/test_liggghts.py, and
# Debian's `lammps` (29 Sep 2021) for the older-LAMMPS wall checks (tests/test_liggghts.py: test_which_lammps_walls_hold_mu_wall,
# test_older_lammps_refuses_commands_of_granwall_decks;
# it puts `lmp` in /usr/bin, while granwall's own `lmp` stays .venv/bin/lmp).
# Idempotent: does nothing when both are present. Never fails CI: when installing is
# impossible it prints why and exits 0 (the tests then skip themselves, saying why).
set -u

skip() {
    echo "liggghts-install: $*; the LIGGGHTS and older-LAMMPS tests will be skipped." >&2
    exit 0
}

if command -v liggghts >/dev/null 2>&1 && [ -x /usr/bin/lmp ]; then
    echo "liggghts-install: already installed ($(dpkg-query -W -f='liggghts ${Version}, lammps ' liggghts 2>/dev/null)$(dpkg-query -W -f='${Version}' lammps 2>/dev/null))."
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
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install "${APT_OPTS[@]}" --no-install-recommends \
    liggghts >/dev/null || skip "apt-get install liggghts failed"
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install "${APT_OPTS[@]}" --no-install-recommends \
    lammps >/dev/null || echo "liggghts-install: apt-get install lammps failed; older-LAMMPS tests will skip" >&2

command -v liggghts >/dev/null 2>&1 || skip "package installed but liggghts still missing"
echo "liggghts-install: installed liggghts $(dpkg-query -W -f='${Version}' liggghts)."
exit 0
