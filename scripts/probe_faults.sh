#!/usr/bin/env bash
# Fault probes for issue 16's promises: run meshmorph against outputs that are
# devices, symlinks, FIFOs and read-only files, a full file system (a 64 KiB tmpfs,
# when root may mount one) and a SIGTERM in the middle of a large write, and check
# after each that no input changed (sha256) and no temporary is left.
#
# Usage: scripts/probe_faults.sh [MESHMORPH_BINARY]   (default: target/debug/meshmorph)
# Ends with "N passed, N failed"; exits 1 when a probe failed.
set -uo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
bin=${1:-$root/target/debug/meshmorph}
if [ ! -x "$bin" ]; then
  cargo build -q -p meshmorph || exit 2
fi
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
work=$(mktemp -d)
mounted=""
cleanup() {
  [ -n "$mounted" ] && umount "$mounted" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
passed=0
failed=0
ok() { echo "PASS $1"; passed=$((passed + 1)); }
bad() { echo "FAIL $1: $2"; failed=$((failed + 1)); }
sums() { (cd "$1" && find . -type f ! -name '.*meshmorph-*' -print0 | sort -z | xargs -0 -r sha256sum); }
leftovers() { find "$@" -name '.*.meshmorph-*' 2>/dev/null; }

cd "$work"
cp "$root/fixtures/plate_spcd.bdf" deck.bdf
cp "$root/fixtures/bracket.bdf" bracket.bdf
before=$(sums .)

# 1. A device node (a private null device, never the real one): written in place.
if [ "$(id -u)" = 0 ] && mknod null c 1 3 2>/dev/null; then
  if "$bin" convert deck.bdf null --to vtu 2>/dev/null && [ -c null ]; then
    ok "device output written in place"
  else
    bad "device output" "not written or not a device any more"
  fi
  mknod full c 1 7
  if "$bin" convert deck.bdf full --to vtu 2>/dev/null; then
    bad "full device" "exit 0 on a write that failed"
  elif [ -c full ]; then
    ok "a full device fails the run and stays a device"
  else
    bad "full device" "replaced"
  fi
  rm -f null full
else
  echo "skip device probes (mknod needs root)"
fi

# 2. A symlink: its target is written, the link stays.
mkdir real && echo old > real/mesh.vtu && ln -s real/mesh.vtu link.vtu
if "$bin" convert deck.bdf link.vtu 2>/dev/null && [ -L link.vtu ] && grep -q VTKFile real/mesh.vtu; then
  ok "symlinked output writes its target"
else
  bad "symlinked output" "link replaced or target not written"
fi
rm -rf real link.vtu

# 3. A FIFO as input: refused at once, no hang.
mkfifo pipe.bdf
if timeout 20 "$bin" convert pipe.bdf out.vtu 2>/dev/null; then
  bad "FIFO input" "exit 0"
elif [ $? = 124 ]; then
  bad "FIFO input" "blocked"
else
  ok "FIFO input refused without blocking"
fi
rm -f pipe.bdf out.vtu

# 4. A read-only output: refused, kept.
echo keep > locked.vtu && chmod 444 locked.vtu
if "$bin" convert deck.bdf locked.vtu 2>/dev/null; then
  bad "read-only output" "replaced"
elif [ "$(cat locked.vtu)" = keep ]; then
  ok "read-only output refused"
else
  bad "read-only output" "changed"
fi
rm -f locked.vtu

# 5. Outputs that are inputs, by other names.
ln deck.bdf hard.bdf
for args in "convert deck.bdf ./deck.bdf" "convert deck.bdf hard.bdf" \
  "quality deck.bdf -o deck.bdf" "audit deck.bdf --json deck.bdf" \
  "morph deck.bdf -o out.bdf --f06 deck.bdf" "morph deck.bdf -o out.vtu --report out.vtu"; do
  # shellcheck disable=SC2086
  if "$bin" $args 2>/dev/null; then bad "$args" "exit 0"; else ok "$args refused"; fi
done
rm -f hard.bdf out.bdf out.vtu

# 6. A full file system: the include copy does not fit, so nothing is written.
if [ "$(id -u)" = 0 ] && mkdir tfs && mount -t tmpfs -o size=64k tmpfs tfs 2>/dev/null; then
  mounted="$work/tfs"
  {
    for i in $(seq 1 2500); do printf 'GRID    %-8d        %-8s%-8s0.\n' "$i" "$((i % 50)).0" "$((i / 50)).0"; done
  } > geom.inc
  printf 'SOL 101\nCEND\nBEGIN BULK\nINCLUDE %s\nSPC1    1       123     1       2500\nSPCD    1       2500    1       0.1\nCROD    1       1       1       2\nENDDATA\n' "'$work/geom.inc'" > main.bdf
  echo "old output" > tfs/out.bdf
  full_before=$(sums tfs)
  "$bin" morph main.bdf -o tfs/out.bdf 2> enospc.err
  code=$?
  if [ "$code" = 0 ]; then
    bad "ENOSPC" "exit 0"
  elif ! grep -q "No space left" enospc.err; then
    bad "ENOSPC" "failed for another reason: $(tail -1 enospc.err)"
  elif [ "$(sums tfs)" = "$full_before" ] && [ -z "$(leftovers tfs)" ]; then
    ok "ENOSPC on the include copy leaves every old file and no temporary"
  else
    bad "ENOSPC" "files changed or temporaries left: $(ls -a tfs)"
  fi
  umount tfs && mounted=""
  rm -f geom.inc main.bdf enospc.err
else
  echo "skip ENOSPC probe (mounting a tmpfs needs root)"
fi

# 7. SIGTERM during a large write: no temporary, the old output kept.
awk 'BEGIN {
  n = 120; m = n + 1;
  print "# vtk DataFile Version 4.2\nbig\nASCII\nDATASET UNSTRUCTURED_GRID";
  printf "POINTS %d double\n", m * m * m;
  for (k = 0; k < m; k++) for (j = 0; j < m; j++) for (i = 0; i < m; i++) printf "%d %d %d\n", i, j, k;
  printf "CELLS %d %d\n", n * n * n, 9 * n * n * n;
  for (k = 0; k < n; k++) for (j = 0; j < n; j++) for (i = 0; i < n; i++) {
    a = (k * m + j) * m + i; b = a + m * m;
    printf "8 %d %d %d %d %d %d %d %d\n", a, a + 1, a + m + 1, a + m, b, b + 1, b + m + 1, b + m;
  }
  printf "CELL_TYPES %d\n", n * n * n;
  for (c = 0; c < n * n * n; c++) print 12;
}' > big.vtk
echo "old output" > big.vtu
"$bin" convert big.vtk big.vtu -O encoding=ascii 2>/dev/null &
pid=$!
for _ in $(seq 1 600); do
  [ -n "$(leftovers .)" ] && break
  sleep 0.01
done
if [ -z "$(leftovers .)" ]; then
  kill "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  echo "skip SIGTERM probe (the write ended before it could be interrupted)"
else
  kill -TERM "$pid"
  wait "$pid"
  code=$?
  if [ "$code" = 143 ] && [ -z "$(leftovers .)" ] && [ "$(cat big.vtu)" = "old output" ]; then
    ok "SIGTERM mid-write removes the temporary and keeps the old output"
  else
    bad "SIGTERM" "exit $code, leftovers: $(leftovers .), output: $(head -c 20 big.vtu)"
  fi
fi
rm -f big.vtk big.vtu

# 8. As an unprivileged user (root reads everything): an unreadable subfolder is
# reported by path and the audit goes on, exit 2; permission denied names the path.
if [ "$(id -u)" = 0 ] && command -v setpriv >/dev/null 2>&1; then
  chmod 755 "$work"
  mkdir -p tree/locked && cp deck.bdf tree/ok.bdf && cp deck.bdf tree/locked/hidden.bdf
  chmod 000 tree/locked && chmod 755 tree
  as_nobody() { setpriv --reuid=65534 --regid=65534 --clear-groups "$@"; }
  as_nobody "$bin" audit tree --recursive --json - > audit.json 2>/dev/null
  code=$?
  if [ "$code" = 2 ] && grep -q '"status": "ok"' audit.json && grep -q 'tree/locked' audit.json; then
    ok "an unreadable subfolder is reported and the audit goes on (exit 2)"
  else
    bad "unreadable subfolder" "exit $code: $(head -c 300 audit.json)"
  fi
  mkdir -p closed && chmod 755 closed
  as_nobody "$bin" morph tree/ok.bdf -o closed/out.vtu 2> denied.err
  if grep -q "closed/out.vtu" denied.err && grep -qi "permission denied" denied.err &&
    ! grep -q "quality before" denied.err; then
    ok "permission denied names the path, before any work"
  else
    bad "permission denied" "$(cat denied.err)"
  fi
  chmod 755 tree/locked
  rm -rf tree closed audit.json denied.err
  chmod 700 "$work"
else
  echo "skip unprivileged probes (setpriv needs root)"
fi

# Every input as it was, and nothing left behind.
if [ "$(sums .)" = "$before" ] && [ -z "$(leftovers .)" ]; then
  ok "inputs unchanged (sha256), no temporaries"
else
  bad "inputs" "changed or temporaries left"
fi
echo "probe_faults: $passed passed, $failed failed"
[ "$failed" = 0 ]
