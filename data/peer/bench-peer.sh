#!/usr/bin/env bash
# Peer comparison (`make bench-peer`): LAMMPS and clathrate on equivalent
# inputs, one core each, printed side by side. The LAMMPS inputs are the
# *.in files next to this script. LAMMPS comes from Debian's `lammps`
# package; `--install` installs it when it is missing. Without LAMMPS the
# comparison is skipped (exit 0) with a message.
# Environment: CLATHRATE (binary, default target/release/clathrate),
# LMP (LAMMPS binary, default lmp), STEPS (default 200).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${CLATHRATE:-target/release/clathrate}
lmp=${LMP:-lmp}
steps=${STEPS:-200}

if ! command -v "$lmp" >/dev/null 2>&1 && [ "${1:-}" = "--install" ]; then
    echo "installing LAMMPS from Debian's packages ..."
    if [ "$(id -u)" = 0 ]; then apt=(apt-get); else apt=(sudo -n apt-get); fi
    DEBIAN_FRONTEND=noninteractive "${apt[@]}" install -y -q lammps >/dev/null 2>&1 ||
        echo "could not install lammps"
fi
if ! command -v "$lmp" >/dev/null 2>&1; then
    echo "LAMMPS ($lmp) not available: peer comparison skipped (make bench-peer INSTALL=1 installs it)"
    exit 0
fi
version=$("$lmp" -h | sed -n 's/^Large-scale Atomic\/Molecular Massively Parallel Simulator - //p' | head -1)
echo "LAMMPS $version (Debian package), serial; clathrate $("$bin" --version | cut -d' ' -f2); $(nproc) cores"

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# particle-steps/s of a LAMMPS run: atoms × steps / loop time of the last run.
lammps() {
    local input=$1
    shift
    (cd "$work" && "$lmp" -in "$here/$input" -screen none -var steps "$steps" "$@" -log log.lammps >/dev/null 2>&1 || true)
    awk '/^Loop time of/ {t=$4; n=$9; m=$12} END {if (t > 0) printf "%.3e", m*n/t; else printf "failed"}' "$work/log.lammps"
}
ours() {
    "$bin" bench --tsv --threads 1 --steps "$steps" "$@" | awk -F'\t' '$2 !~ /^(\+|portable)/ {print $1 "\t" $5}'
}

mapfile -t granular < <(ours --only granular --sizes 10000,40000)
mapfile -t mie < <(ours --only mie)
row() {
    local name=$1 theirs=$2 mine=$3
    awk -v n="$name" -v a="$theirs" -v b="$mine" 'BEGIN {
        r = (a + 0 > 0) ? sprintf("%.2f×", b / a) : "-";
        printf "%-24s %16s %16s %8s\n", n, a, b, r }'
}
printf "%-24s %16s %16s %8s\n" "kernel" "LAMMPS p-s/s" "clathrate p-s/s" "ratio"
row "granular 10000" "$(lammps granular.in -var n 10000)" "$(echo "${granular[0]}" | cut -f2)"
row "granular 40000" "$(lammps granular.in -var n 40000)" "$(echo "${granular[1]}" | cut -f2)"
row "mie rc=6σ 10000" "$(lammps mie.in -var rc 6.0)" "$(echo "${mie[0]}" | cut -f2)"
row "mie rc=2.5σ 10000" "$(lammps mie.in -var rc 2.5)" "$(echo "${mie[1]}" | cut -f2)"
