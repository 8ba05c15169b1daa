#!/usr/bin/env python3
"""The scale issue's case: a tapered, swept wing in a box, as a hexahedral (or
tetrahedral) VTU, with a motion spec that bends and twists the wing.

  scripts/make_large_case.py OUT_DIR [--scale 8.5m|1m|100k] [--cells hex|tet]

Writes OUT_DIR/wing.vtu (binary, appended raw), OUT_DIR/wing_motion.csv (the wing
surface's displacements) and OUT_DIR/motion.toml (the box's faces fixed, the wing's
surface moved by the CSV). Deterministic, numpy only, no mesher.

The mesh is a structured grid in index space (i chordwise, j normal to the wing, k
spanwise) with the wing's cells removed: cells i0 <= i < i1, j0 <= j < j1, k < k1.
The grid is mapped so that the removed block is the wing: its leading edge swept by
30 degrees, its chord tapering from 1 at the root (the box's face z = 0, a symmetry
plane) to 0.5 at the tip (span 2), its section a blunt symmetric profile 12% thick
(thick at both edges, so that no cell there degenerates). Grid lines grade
geometrically from the wing to the box's faces (x in [0, 8], y in [-3, 3], z in
[0, 4]).

Motion: tip deflection 10% of the span (dy = 0.2 (z / 2)^2), and a twist growing
linearly to 5 degrees at the tip (leading edge up), about the quarter-chord line.

Sizes (nodes, hexahedra, wing surface nodes): 8.5m 8,517,300, 7,867,128 and
131,259 (15 s, 2 GB); 1m 1,048,905, 951,660 and 31,862; 100k 106,932, 92,502 and
6,900. `--cells tet` splits each hexahedron into six tetrahedra (the same split in
every one, so that faces match).
"""
import argparse
import os
import sys

import numpy as np

SCALES = {"8.5m": 1.0, "1m": 0.4902, "100k": 0.2276}
SPAN, ROOT_CHORD, TAPER, SWEEP_DEG, THICKNESS = 2.0, 1.0, 0.5, 30.0, 0.12
BOX = (8.0, 3.0, 4.0)  # x length, y half-height, z length
X_ROOT_LE = 2.5
TIP_DEFLECTION, TIP_TWIST_DEG = 0.1 * SPAN, 5.0


def graded(n, length, first, towards_end):
    """n + 1 positions over [0, length], geometric, the first step `first` at the
    end `towards_end` says (True: the steps shrink towards `length`)."""
    if n == 0:
        return np.array([0.0])
    # Solve first * (r^n - 1) / (r - 1) = length for r by bisection.
    lo, hi = 1e-6, 10.0
    for _ in range(200):
        r = 0.5 * (lo + hi)
        s = n * first if abs(r - 1) < 1e-12 else first * (r ** n - 1) / (r - 1)
        lo, hi = (r, hi) if s < length else (lo, r)
    steps = first * r ** np.arange(n)
    t = np.concatenate([[0.0], np.cumsum(steps)])
    t *= length / t[-1]
    return length - t[::-1] if towards_end else t


def sizes(f):
    """Index-space sizes at scale f: cells before, on and after the wing in each
    direction."""
    c = lambda v, least=2: max(least, int(round(v * f)))
    return dict(ci_before=c(40), ci_wing=c(250), ci_after=c(39),
                cj_side=c(40), cj_wing=c(8), cz_wing=c(250), cz_after=c(39))


def make(scale, cells):
    f = SCALES[scale]
    s = sizes(f)
    ni = s["ci_before"] + s["ci_wing"] + s["ci_after"] + 1
    nj = 2 * s["cj_side"] + s["cj_wing"] + 1
    nk = s["cz_wing"] + s["cz_after"] + 1
    i0, i1 = s["ci_before"], s["ci_before"] + s["ci_wing"]
    j0, j1 = s["cj_side"], s["cj_side"] + s["cj_wing"]
    k1 = s["cz_wing"]

    # Spanwise: uniform on the wing, graded to the box's top.
    dz = SPAN / s["cz_wing"]
    z_line = np.concatenate([np.linspace(0, SPAN, k1 + 1),
                             SPAN + graded(s["cz_after"], BOX[2] - SPAN, dz, False)[1:]])
    zs = np.minimum(z_line, SPAN)  # the wing's section beyond the tip is the tip's
    chord = ROOT_CHORD * (1 - (1 - TAPER) * zs / SPAN)
    x_le = X_ROOT_LE + np.tan(np.radians(SWEEP_DEG)) * zs

    # Chordwise parameter: s in [0, 1] on the wing, graded outside (in units of the
    # local chord's step) to the box's ends.
    sw = np.linspace(0.0, 1.0, s["ci_wing"] + 1)
    ds = 1.0 / s["ci_wing"]
    # Blunt symmetric section: half-thickness never below 35% of its largest.
    half = 0.5 * THICKNESS * (0.35 + 0.65 * np.sin(np.pi * sw) ** 0.5)

    X = np.empty((nk, nj, ni))
    Y = np.empty((nk, nj, ni))
    for k in range(nk):
        c, le = chord[k], x_le[k]
        front = le - graded(s["ci_before"], le, ds * c, False)[::-1]  # 0 .. le
        back = le + c + graded(s["ci_after"], BOX[0] - le - c, ds * c, False)
        x_row = np.concatenate([front[:-1], le + c * sw, back[1:]])
        # Half-thickness along the row: the section's on the wing, its edge values
        # carried to the box's ends.
        h = np.concatenate([np.full(i0, half[0] * c), half * c, np.full(ni - i1 - 1, half[-1] * c)])
        X[k] = x_row[None, :]
        # Normal direction: within the wing's thickness linear, outside graded.
        u = np.linspace(-1.0, 1.0, s["cj_wing"] + 1)
        dy_wing = 2.0 * h / s["cj_wing"]
        for i in range(ni):
            side = graded(s["cj_side"], BOX[1] - h[i], dy_wing[i], False)
            y = np.concatenate([-(h[i] + side[::-1])[:-1], h[i] * u, (h[i] + side)[1:]])
            Y[k, :, i] = y
    Z = np.broadcast_to(z_line[:, None, None], (nk, nj, ni))
    points = np.stack([X.ravel(), Y.ravel(), np.ascontiguousarray(Z).ravel()], axis=1)

    # Hexahedra of the grid but the wing's.
    idx = lambda i, j, k: (k * nj + j) * ni + i
    K, J, I = np.meshgrid(np.arange(nk - 1), np.arange(nj - 1), np.arange(ni - 1), indexing="ij")
    keep = ~((I >= i0) & (I < i1) & (J >= j0) & (J < j1) & (K < k1))
    I, J, K = I[keep], J[keep], K[keep]
    corners = [idx(I, J, K), idx(I + 1, J, K), idx(I + 1, J + 1, K), idx(I, J + 1, K),
               idx(I, J, K + 1), idx(I + 1, J, K + 1), idx(I + 1, J + 1, K + 1), idx(I, J + 1, K + 1)]
    hexes = np.stack(corners, axis=1).astype(np.int64)
    del corners, I, J, K, keep
    if cells == "tet":
        # Six tetrahedra about the diagonal 0-6 (Kuhn): the same split in every
        # hexahedron, so that neighbours' faces match.
        split = [(0, 1, 2, 6), (0, 2, 3, 6), (0, 3, 7, 6), (0, 7, 4, 6), (0, 4, 5, 6), (0, 5, 1, 6)]
        conn = np.concatenate([hexes[:, list(t)] for t in split], axis=0)
        # Keep each hexahedron's six together (cell order by hexahedron).
        conn = conn.reshape(6, -1, 4).transpose(1, 0, 2).reshape(-1, 4)
        vtk_type, per = 10, 4
    else:
        conn, vtk_type, per = hexes, 12, 8
    del hexes

    # The wing's surface nodes: on the removed block's boundary.
    ii, jj, kk = np.meshgrid(np.arange(ni), np.arange(nj), np.arange(nk), indexing="ij")
    in_block = (ii >= i0) & (ii <= i1) & (jj >= j0) & (jj <= j1) & (kk <= k1)
    inside = (ii > i0) & (ii < i1) & (jj > j0) & (jj < j1) & (kk < k1)
    wing = in_block & ~inside
    wi, wj, wk = np.nonzero(wing)
    wing_ids = idx(wi, wj, wk)
    del ii, jj, kk, in_block, inside, wing
    return points, conn, vtk_type, per, np.sort(wing_ids), (ni, nj, nk), (x_le, chord, z_line)


def displacement(p):
    """Bend and twist: rotation about the quarter-chord line by the local twist
    (leading edge up), then the bend."""
    z = np.clip(p[:, 2], 0.0, SPAN)
    eta = z / SPAN
    chord = ROOT_CHORD * (1 - (1 - TAPER) * eta)
    x_qc = X_ROOT_LE + np.tan(np.radians(SWEEP_DEG)) * z + 0.25 * chord
    theta = -np.radians(TIP_TWIST_DEG) * eta
    dx, dy = p[:, 0] - x_qc, p[:, 1]
    c, s = np.cos(theta), np.sin(theta)
    out = np.zeros_like(p)
    out[:, 0] = c * dx - s * dy - dx
    out[:, 1] = s * dx + c * dy - dy + TIP_DEFLECTION * eta ** 2
    return out


def write_vtu(path, points, conn, vtk_type, per):
    """An UnstructuredGrid with appended raw data (64-bit headers)."""
    n, m = len(points), len(conn)
    arrays = [("Points", np.ascontiguousarray(points, dtype="<f8"), "Float64", 3),
              ("connectivity", np.ascontiguousarray(conn, dtype="<i8").ravel(), "Int64", 1),
              ("offsets", (np.arange(1, m + 1, dtype="<i8") * per), "Int64", 1),
              ("types", np.full(m, vtk_type, dtype="u1"), "UInt8", 1)]
    offset, xml = 0, {}
    for name, a, kind, comps in arrays:
        xml[name] = (f'<DataArray type="{kind}" Name="{name}" NumberOfComponents="{comps}" '
                     f'format="appended" offset="{offset}"/>')
        offset += 8 + a.nbytes
    head = ('<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" '
            'byte_order="LittleEndian" header_type="UInt64">\n<UnstructuredGrid>\n'
            f'<Piece NumberOfPoints="{n}" NumberOfCells="{m}">\n'
            f'<Points>{xml["Points"]}</Points>\n'
            f'<Cells>{xml["connectivity"]}{xml["offsets"]}{xml["types"]}</Cells>\n'
            '</Piece>\n</UnstructuredGrid>\n<AppendedData encoding="raw">\n_')
    with open(path, "wb") as f:
        f.write(head.encode())
        for _, a, _, _ in arrays:
            f.write(np.uint64(a.nbytes).tobytes())
            f.write(a.tobytes())
        f.write(b"\n</AppendedData>\n</VTKFile>\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--scale", choices=sorted(SCALES), default="8.5m")
    ap.add_argument("--cells", choices=["hex", "tet"], default="hex")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    points, conn, vtk_type, per, wing_ids, shape, _ = make(args.scale, args.cells)
    write_vtu(os.path.join(args.out, "wing.vtu"), points, conn, vtk_type, per)
    # Rows for every boundary node the spec's box selects: the wing's surface, and
    # the symmetry plane's nodes beside its root (which the motion leaves still).
    lo = points[wing_ids].min(axis=0) - 1e-6
    hi = points[wing_ids].max(axis=0) + 1e-6
    ni, nj, nk = shape
    in_box = np.all((points >= lo) & (points <= hi), axis=1)
    on_root_plane = np.zeros(len(points), bool)
    on_root_plane[: ni * nj] = True
    rows = np.union1d(wing_ids, np.nonzero(in_box & on_root_plane)[0])
    d = displacement(points[rows])
    d[points[rows, 2] == 0.0] = 0.0
    with open(os.path.join(args.out, "wing_motion.csv"), "w") as f:
        f.write("id,dx,dy,dz\n")
        np.savetxt(f, np.column_stack([rows + 1, d]), fmt=["%d", "%.17g", "%.17g", "%.17g"], delimiter=",")
    box = ", ".join(f"{v:.9g}" for v in (*lo, *hi))
    with open(os.path.join(args.out, "motion.toml"), "w") as f:
        f.write(f"# The wing ({len(wing_ids)} surface nodes) bends (tip deflection {TIP_DEFLECTION:g}, 10% of\n"
                f"# the span) and twists ({TIP_TWIST_DEG:g} degrees at the tip); the box's faces stay.\n"
                "# Made by scripts/make_large_case.py.\n"
                "[[group]]\nselect = { all_boundary = true }\nmotion = \"fixed\"\n\n"
                f"[[group]]\nselect = {{ box = [{box}] }}\nboundary_only = true\n"
                "motion = { displacement_file = \"wing_motion.csv\" }\n")
    print(f"{len(points)} nodes, {len(conn)} {'tetrahedra' if args.cells == 'tet' else 'hexahedra'}, "
          f"{len(wing_ids)} wing surface nodes, grid {ni} x {nj} x {nk}", file=sys.stderr)


if __name__ == "__main__":
    main()
