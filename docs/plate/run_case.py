"""Run one plate slide and save its curve and the fields around every slip (npz), for docs/make_plate_figs.py.

    python docs/plate/run_case.py OUT.npz LENGTH_NM WIDTH_NM ANGLE_DEG LATERAL NORMAL END_NM [STEP_NM [MAX_SLIPS]]

MAX_SLIPS: stop after that many slips (the b = L = 100 nm runs of Fig. 14 need only the first solitons).
"""

import sys
import time

import numpy as np

from continuum.plate import build, solver_options
from continuum.ribbon import Case, fields_for, init_path, step


def main(argv):
    out, L, b, ang, lat, nor, end = argv[:7]
    step_nm = float(argv[7]) if len(argv) > 7 else 0.0025
    max_slips = int(argv[8]) if len(argv) > 8 else 10**9
    case = Case(float(L), float(b), float(ang), "slide", float(end), lateral=lat, normal=nor)
    model, path, info = build(case, fields_for(case)[0])
    opts = solver_options(step_nm)
    t0 = time.perf_counter()
    st = init_path(model, path, opts)
    rows, snaps = [(st.t, *st.reaction, st.energy, 0, st.iterations)], {}
    while st.t < path.t_end - 1e-12:
        prev = st
        st = step(model, path, st, opts)
        rows.append((st.t, *st.reaction, st.energy, int(st.slip), st.iterations))
        if st.slip:
            k = len(rows) - 1
            snaps[f"pre_{k}"] = model.full(prev.q, path.end(prev.t))
            snaps[f"post_{k}"] = model.full(st.q, path.end(st.t))
        print(f"t {st.t:.5f} F {st.reaction[0]:.4f} slip {st.slip} its {st.iterations} "
              f"wall {time.perf_counter() - t0:.1f}", flush=True)
        if st.slip:  # saved after every slip, so that a run stopped later keeps them
            _save(out, rows, time.perf_counter() - t0, model, ang, snaps)
        if len(snaps) // 2 >= max_slips:
            break
    wall = time.perf_counter() - t0
    _save(out, rows, wall, model, ang, snaps)
    print(f"done {out}: {model.n_dofs} dofs, {len(rows)} steps, {wall:.1f} s")


def _save(out, rows, wall, model, ang, snaps):
    g = model.grid
    np.savez(out, curve=np.array(rows), wall_s=wall, L=g.length_nm, b=g.width_nm, nx=g.nx, ny=g.ny,
             angle=float(ang), dofs=model.n_dofs, **snaps)


if __name__ == "__main__":
    main(sys.argv[1:])
