#!/usr/bin/env bash
# Installs what the build and the tests need on a fresh Debian 12 machine (run as root):
# libhdf5 with its headers and pkg-config (the hdf5-metno crate links it), hdf5-tools
# (h5dump) and h5py + numpy, the independent readers of the HDF5 tests, pandas (the CSV
# tests read every map column with it) and xarray + h5netcdf (scripts/hexamap_xarray.py
# and its test). Idempotent and
# quiet: apt and pip run only for what is missing, and print only when they fail.
set -euo pipefail

log=$(mktemp)
trap 'rm -f "$log"' EXIT
run() {
    "$@" >"$log" 2>&1 || { cat "$log" >&2; echo "setup.sh: failed: $*" >&2; exit 1; }
}

missing=()
for p in libhdf5-dev hdf5-tools pkg-config strace; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
need_python=false
python_modules=(h5py numpy pandas xarray h5netcdf)
python3 -c "import $(IFS=,; echo "${python_modules[*]}")" 2>/dev/null || need_python=true
# A bare Debian python3 has no pip: Debian's package brings it.
if $need_python && ! python3 -m pip --version >/dev/null 2>&1; then
    missing+=(python3-pip)
fi
if ((${#missing[@]})); then
    export DEBIAN_FRONTEND=noninteractive
    run apt-get update
    run apt-get install -y "${missing[@]}"
fi

if $need_python; then
    pip=(python3 -m pip install --quiet --disable-pip-version-check --root-user-action=ignore)
    # Debian's own python3 is "externally managed" (PEP 668); other Pythons are not.
    if python3 -c 'import sys, sysconfig, os; sys.exit(not os.path.exists(os.path.join(sysconfig.get_path("stdlib"), "EXTERNALLY-MANAGED")))'; then
        pip+=(--break-system-packages)
    fi
    run "${pip[@]}" "${python_modules[@]}"
fi
