#!/usr/bin/env bash
# granflow's one install script: used by the README, .ci/run and the Dockerfile.
#
#   bash scripts/install.sh              Debian's FEniCSx stack for this release, OpenBLAS, MPI, and .venv
#                                        (with the system site packages, so dolfinx is visible) holding granflow
#   bash scripts/install.sh --pypi       Debian 13 only: .venv from PyPI instead (dolfinx 0.11's wheel with
#                                        PETSc 3.25 and MPICH; the versions in scripts/pypi-requirements.txt)
#   bash scripts/install.sh --paraview   adds ParaView (pvpython) and a virtual display, for pictures
#
# Supported: Debian 12 (bookworm: dolfinx 0.5.2, PETSc 3.18) and Debian 13 (trixie: dolfinx 0.9.0, PETSc 3.22);
# another release, or a dolfinx granflow does not know, is refused (exit 2). Idempotent: a second run only
# checks and takes seconds.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"

pypi=0
paraview=0
for arg in "$@"; do
  case "$arg" in
    --pypi) pypi=1 ;;
    --paraview) paraview=1 ;;
    *) echo "install.sh: unknown option '$arg' (allowed: --pypi, --paraview)" >&2; exit 2 ;;
  esac
done

release="unknown"
if [ -r /etc/os-release ]; then
  # shellcheck disable=SC1091
  release="$(. /etc/os-release && echo "${ID:-unknown} ${VERSION_CODENAME:-unknown}")"
fi

# Each platform's packages, in this one place. Both releases name the stack alike; what they bring differs
# (docs/platforms.md).
FENICSX_PACKAGES=(
  python3-dolfinx-real python3-petsc4py-real python3-mpi4py python3-gmsh python3-h5py
  python3-yaml python3-matplotlib python3-pytest python3-numpy python3-scipy python3-venv
  python3-ufl python3-basix python3-ffcx
  libopenblas0-pthread mpi-default-bin
)
# --pypi: Python and venv from Debian, everything else from PyPI (scripts/pypi-requirements.txt), but for the
# system libraries PyPI's gmsh links (OpenGL and X11 for its unused GUI, OpenMP) and the C compiler and Python
# headers with which ffcx compiles the forms
PYPI_PACKAGES=(python3 python3-venv python3-pip python3-dev gcc libc6-dev ca-certificates
  libglu1-mesa libgl1 libxrender1 libxcursor1 libxfixes3 libxext6 libxft2 libfontconfig1 libxinerama1 libx11-6 libgomp1)
case "$release" in
  "debian bookworm")
    if [ "$pypi" = 1 ]; then
      echo "install.sh: --pypi needs Debian 13 (trixie): PyPI's dolfinx wheel needs Python >= 3.12; Debian 12 has 3.11" >&2
      exit 2
    fi
    APT_PACKAGES=("${FENICSX_PACKAGES[@]}") ;;
  "debian trixie")
    if [ "$pypi" = 1 ]; then APT_PACKAGES=("${PYPI_PACKAGES[@]}"); else APT_PACKAGES=("${FENICSX_PACKAGES[@]}"); fi ;;
  *)
    echo "install.sh: this system is '$release' (/etc/os-release); granflow supports Debian 12 (bookworm)" \
         "and Debian 13 (trixie)" >&2
    exit 2 ;;
esac
if [ "$paraview" = 1 ]; then APT_PACKAGES+=(paraview python3-paraview xvfb xauth); fi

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

# a .venv of the other kind (system site packages or not) is made anew
kind="debian"
if [ "$pypi" = 1 ]; then kind="pypi"; fi
existing="$(cat .venv/.granflow-kind 2>/dev/null || echo debian)"
if [ -x .venv/bin/python ] && [ "$existing" != "$kind" ]; then
  echo "install.sh: .venv was made for '$existing': made anew for '$kind'"
  rm -rf .venv
fi
if [ ! -x .venv/bin/python ]; then
  if [ "$pypi" = 1 ]; then
    /usr/bin/python3 -m venv .venv
  else
    /usr/bin/python3 -m venv --system-site-packages .venv
  fi
  echo "$kind" > .venv/.granflow-kind
fi
if [ "$pypi" = 1 ] && { [ ! -e .venv/.granflow-pypi ] || [ scripts/pypi-requirements.txt -nt .venv/.granflow-pypi ]; }; then
  .venv/bin/python -m pip install -q -r scripts/pypi-requirements.txt
  touch .venv/.granflow-pypi
fi
if ! .venv/bin/python -c "import granflow, dolfinx" >/dev/null 2>&1 || [ pyproject.toml -nt .venv/.granflow-installed ]; then
  build_isolation="--no-build-isolation"
  if [ "$pypi" = 1 ]; then build_isolation=""; fi
  .venv/bin/python -m pip install -q $build_isolation --no-deps -e .
  touch .venv/.granflow-installed
fi
# refuses (exit 2) a dolfinx outside the releases granflow supports
.venv/bin/python -m granflow.fenicsx
