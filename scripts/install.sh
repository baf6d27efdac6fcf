#!/usr/bin/env bash
# granflow's one install script: used by the README, .ci/run and the Dockerfile.
# Installs Debian 12's FEniCSx stack (dolfinx 0.5.2), OpenBLAS, MPI and the Python tools, then makes
# .venv with the system site packages (so dolfinx is visible) and installs granflow into it (editable).
# Idempotent: a second run only checks and takes seconds.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"

APT_PACKAGES=(
  python3-dolfinx-real python3-petsc4py-real python3-mpi4py python3-gmsh python3-h5py
  python3-yaml python3-matplotlib python3-pytest python3-numpy python3-scipy python3-venv
  python3-ufl python3-basix python3-ffcx
  libopenblas0-pthread mpi-default-bin
)
# `install.sh --paraview` adds ParaView (pvpython) and a virtual display to make pictures headless
# (benchmarks/paraview_picture.py); ~450 MB, not needed to run or test granflow.
if [ "${1:-}" = "--paraview" ]; then APT_PACKAGES+=(paraview python3-paraview xvfb xauth); fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "install.sh: apt-get install ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# MUMPS is ~6x faster on OpenBLAS than on Debian's reference BLAS (solver-notes.md).
for alt in libblas.so.3-x86_64-linux-gnu liblapack.so.3-x86_64-linux-gnu; do
  if update-alternatives --query "$alt" >/dev/null 2>&1; then
    target=$(update-alternatives --query "$alt" | awk '/^Alternative:/ {print $2}' | grep openblas | head -n1 || true)
    if [ -n "$target" ]; then $SUDO update-alternatives --set "$alt" "$target" >/dev/null; fi
  fi
done

if [ ! -x .venv/bin/python ]; then
  /usr/bin/python3 -m venv --system-site-packages .venv
fi
if ! .venv/bin/python -c "import granflow, dolfinx" >/dev/null 2>&1 || [ pyproject.toml -nt .venv/.granflow-installed ]; then
  .venv/bin/python -m pip install -q --no-build-isolation --no-deps -e .
  touch .venv/.granflow-installed
fi
.venv/bin/python -c "import dolfinx, gmsh, granflow; print('install.sh: dolfinx', dolfinx.__version__, '| gmsh', gmsh.__version__, '| granflow', granflow.__version__)"
