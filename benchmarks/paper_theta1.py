"""How the paper's 14-element θ1 (Zou & Schueller, Section 4.1) relates to the
base parameters that LinearParametrization finds on the five-bar.

The paper's entries are products of a rod mass and a monomial of (l11, l21), so each
is one of the lifted parameters. The script stacks the lifted regressor over random
states, and reports: which lifted columns are identically zero, the rank of the
paper's 14 columns, whether they span the whole regressor, and the linear map
θ1(base) = T θ1(paper) (``par.adapted_map`` of ``LinearParametrization(adapted=...)``).

Run: python benchmarks/paper_theta1.py
"""

import checkout  # noqa: F401  (this checkout's parallel_adaptive)
import numpy as np

import parallel_adaptive as pa
from parallel_adaptive.experiments.paper import PAPER_THETA1 as PAPER  # (paper symbol, lifted parameter)
from parallel_adaptive.identification import lifting


def main() -> None:
    nominal = pa.load_robot("five_bar", "nominal")
    par = pa.LinearParametrization(nominal, ["l11", "l21"], inertia="rods")
    rng = np.random.default_rng(1)
    states = lifting.random_states(nominal, par.uncertain, 60, rng)
    W = np.vstack([par.lifted_dynamic_regressor(s.q, s.v, s.w, s.w_dot) for s in states])
    names = par.lifted_names
    norms = np.linalg.norm(W, axis=0)
    zero = [n for n, c in zip(names, norms, strict=True) if c < 1e-12 * norms.max()]
    paper_columns = [names.index(lifted) for _, lifted in PAPER]
    Wp = W[:, paper_columns]
    s = np.linalg.svd(Wp / np.linalg.norm(Wp, axis=0), compute_uv=False)
    rank_paper = int(np.sum(s > 1e-9 * s[0]))
    others = [i for i in range(len(names)) if i not in paper_columns and norms[i] >= 1e-12 * norms.max()]
    outside = np.linalg.lstsq(Wp, W[:, others], rcond=None)[0] if others else np.zeros((14, 0))
    spans = not others or np.abs(Wp @ outside - W[:, others]).max() < 1e-9 * np.abs(W).max()
    T = par.base_map[:, paper_columns]
    print(f"lifted parameters: {len(names)}; identically zero columns: {len(zero)}")
    print(f"base parameters: {par.n_dynamic}; rank of the paper's 14 columns: {rank_paper}")
    print(f"lifted columns outside the paper's set that are not zero: {[names[i] for i in others]}")
    print(f"the paper's 14 columns span the whole dynamics: {spans}")
    print("\nθ1(base) = T θ1(paper); rows: base parameters, entries: paper symbols")
    for row, name in enumerate(par.dynamic_parameter_names):
        terms = " ".join(f"{T[row, j]:+.0f}·({PAPER[j][0]})" for j in np.flatnonzero(np.abs(T[row]) > 1e-9))
        print(f"  {name:32s} = {terms}")
    alone = []
    for j in range(14):
        rows = np.flatnonzero(np.abs(T[:, j]) > 1e-9)
        if rows.size == 1 and np.count_nonzero(np.abs(T[rows[0]]) > 1e-9) == 1:
            alone.append(PAPER[j][0])
    print(f"\npaper entries identifiable on their own: {len(alone)} of 14: {', '.join(alone)}")
    print(f"the other {14 - len(alone)} enter only through the {par.n_dynamic - len(alone)} combinations above")

if __name__ == "__main__":
    main()
