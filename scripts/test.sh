#!/usr/bin/env bash
# The one test command: builds the oracle venv on first use (or when its pinned
# requirements change), then runs every Rust test in the workspace. CI runs this
# same script through .ci/run.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

venv="$root/.venv"
req="$root/scripts/requirements-oracle.txt"
stamp="$venv/.meshmorph-requirements"
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "scripts/test.sh: building the oracle venv in .venv (pinned in scripts/requirements-oracle.txt)"
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet --upgrade pip
  "$venv/bin/python" -m pip install --quiet -r "$req"
  echo "$want" > "$stamp"
fi
export MESHMORPH_ORACLE_PYTHON="$venv/bin/python"

# Debian packages the tests use: Chromium draws the HTML reports and SVG pictures,
# ParaView's pvpython is a reference reader of `meshmorph verify`, DejaVu is the
# pictures' font, OpenFOAM (blockMesh, checkMesh, gmshToFoam, polyDualMesh, and
# its tutorials' blockMeshDicts) makes and checks polyMesh cases. Each is installed when missing (as root, with apt), and the tests
# that need it then fail rather than skip.
need=()
command -v chromium >/dev/null 2>&1 || need+=(chromium)
command -v pvpython >/dev/null 2>&1 || need+=(paraview python3-paraview)
[ -e /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ] || need+=(fonts-dejavu-core)
command -v checkMesh >/dev/null 2>&1 || need+=(openfoam)
# CGNS: the crate builds on Debian's HDF5; cgnscheck (cgns-convert) checks what
# it writes.
pkg-config --exists hdf5 2>/dev/null || need+=(libhdf5-dev pkg-config)
command -v cgnscheck >/dev/null 2>&1 || need+=(cgns-convert)
[ -d /usr/share/doc/openfoam-examples/examples ] || need+=(openfoam-examples)
# MPI: the mpi feature builds on Open MPI (rsmpi's bindings are made with libclang),
# and its tests run mpirun.
command -v mpicc >/dev/null 2>&1 || need+=(libopenmpi-dev openmpi-bin)
# (The unversioned libclang.so and clang's headers come with libclang-dev only.)
ls /usr/lib/llvm-*/lib/libclang.so >/dev/null 2>&1 || need+=(libclang-dev)
if [ ${#need[@]} -gt 0 ] && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "scripts/test.sh: installing Debian's ${need[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -q --no-install-recommends "${need[@]}" >/dev/null 2>&1 ||
    { apt-get update -q >/dev/null 2>&1 && apt-get install -y -q --no-install-recommends "${need[@]}" >/dev/null 2>&1; } ||
    echo "scripts/test.sh: could not install ${need[*]}; the tests that need them will be skipped"
fi
if command -v chromium >/dev/null 2>&1; then
  export MESHMORPH_REQUIRE_CHROMIUM=1
fi
if command -v pvpython >/dev/null 2>&1; then
  export MESHMORPH_REQUIRE_PVPYTHON=1
fi
if command -v checkMesh >/dev/null 2>&1 && [ -d /usr/share/doc/openfoam-examples/examples ]; then
  export MESHMORPH_REQUIRE_OPENFOAM=1
fi
if command -v cgnscheck >/dev/null 2>&1; then
  export MESHMORPH_REQUIRE_CGNS=1
fi

cargo test --workspace --locked --features meshmorph/cgns "$@"

# The Python package (python/): built into the venv (a debug build: the tests are
# small) when its sources or the crates under it changed, then its pytest suite,
# which compares it with meshio, pyvista and the binary just built.
pystamp="$venv/.meshmorph-python"
pywant=$(git ls-files -z python crates Cargo.lock | xargs -0 sha256sum | sha256sum | cut -d' ' -f1)
if [ "$(cat "$pystamp" 2>/dev/null)" != "$pywant" ]; then
  echo "scripts/test.sh: building the Python package into .venv (maturin, debug)"
  MATURIN_PEP517_ARGS="--profile dev --locked" "$venv/bin/python" -m pip install --quiet ./python
  echo "$pywant" > "$pystamp"
fi
(cd "$root/target" && MESHMORPH_BIN="$root/target/debug/meshmorph" "$venv/bin/python" -m pytest -q -p no:cacheprovider "$root/python/tests")

# Issue 16's fault probes against the binary the tests built: devices, symlinks,
# FIFOs, read-only files, a full tmpfs, SIGTERM mid-write; inputs checksummed.
bash scripts/probe_faults.sh target/debug/meshmorph

# Morphs over MPI ranks (the mpi feature, on Open MPI): built and tested last, as
# the feature rebuilds the binary. The workspace's features as above plus mpi, so
# that only the crates under the feature build again.
cargo test --workspace --locked --features meshmorph/cgns,meshmorph/mpi --test mpi
