"""The peer beside `cargo xtask bench-scaling`: NumPy/SciPy's dense solvers on the same
problems as the large-model modal benchmarks (crates/modal/benches/large.rs, issue 11).

The problems are `driveline::samples::lumped_chain(n, branched)`: a chain grounded at its
first body (or a comb, every fourth body hanging off the body two before it), inertias
0.01 (1 + 15 (i mod 7)) kg m², stiffnesses 1e4 (1 + 25 (i mod 5)) N m/rad, a 1e3 N m/rad
ground spring on body 0, a relative damper of 0.5 N m s/rad on every element and 1 N m s/rad
to ground. Per size it times

* `all_undamped`: `scipy.linalg.eigh(K, M)`, every eigenpair (the benchmark's counterpart
  also computes energy shares, which are not timed here);
* `all_damped`: the above plus `numpy.linalg.eig` of the `2n × 2n` first-order matrix
  `[[0, I], [−M⁻¹K, −M⁻¹C]]`, every eigenpair;

best of a few runs, and fits the growth exponent as the xtask does (least squares of ln t on
ln n). Dense solvers are O(n³) in time and O(n²) in memory: 10 000 bodies (an 800 MB matrix,
minutes) are not run.

    python -m venv /tmp/peer && /tmp/peer/bin/pip install numpy scipy
    /tmp/peer/bin/python crates/python/bench/modes_scaling.py
    cargo bench -p wheelspeed-modal --bench large && cargo xtask bench-scaling
"""

import math
import time

import numpy as np
import scipy.linalg

SIZES = (19, 100, 1000)


def lumped_chain(n: int, branched: bool):
    """K, C and M of `samples::lumped_chain(n, branched)` (the same formulas)."""
    inertias = 0.01 * (1.0 + (np.arange(n) % 7) * 15.0)
    k = np.zeros((n, n))
    c = np.zeros((n, n))
    k[0, 0] += 1e3
    c[0, 0] += 1.0
    for i in range(1, n):
        j = i - 2 if branched and i % 4 == 3 else i - 1
        stiffness = 1e4 * (1.0 + (i % 5) * 25.0)
        for matrix, value in ((k, stiffness), (c, 0.5)):
            matrix[i, i] += value
            matrix[j, j] += value
            matrix[i, j] -= value
            matrix[j, i] -= value
    return k, c, np.diag(inertias)


def best_of(runs: int, work) -> float:
    best = math.inf
    for _ in range(runs):
        start = time.perf_counter()
        work()
        best = min(best, time.perf_counter() - start)
    return best


def first_order(k, c, m):
    n = k.shape[0]
    m_inv = np.diag(1.0 / np.diag(m))
    return np.block([[np.zeros((n, n)), np.eye(n)], [-m_inv @ k, -m_inv @ c]])


def exponent(points):
    """Least-squares slope of ln t against ln n."""
    xs = [math.log(n) for n, _ in points]
    ys = [math.log(t) for _, t in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx


def duration(seconds: float) -> str:
    if seconds >= 1.0:
        return f"{seconds:.3f} s"
    if seconds >= 1e-3:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds * 1e6:.1f} µs"


def main() -> None:
    rows = []
    for kind, branched in (("chain", False), ("comb", True)):
        undamped, damped = [], []
        for n in SIZES:
            k, c, m = lumped_chain(n, branched)
            runs = 20 if n < 1000 else 3
            t_eigh = best_of(runs, lambda: scipy.linalg.eigh(k, m))
            a = first_order(k, c, m)
            t_eig = best_of(runs, lambda: np.linalg.eig(a))
            undamped.append((n, t_eigh))
            damped.append((n, t_eigh + t_eig))
        rows.append((f"all_undamped_{kind} (scipy eigh)", undamped))
        rows.append((f"all_damped_{kind} (eigh + numpy eig)", damped))
    header = ["peer (best of runs)"] + [f"n = {n}" for n in SIZES] + ["fitted exponent", "last step"]
    print("| " + " | ".join(header) + " |")
    print("|" + "|".join("---" for _ in header) + "|")
    for name, points in rows:
        cells = [name] + [duration(t) for _, t in points]
        cells += [f"{exponent(points):.2f}", f"{exponent(points[-2:]):.2f}"]
        print("| " + " | ".join(cells) + " |")
    print(f"numpy {np.__version__}, scipy {scipy.__version__}")


if __name__ == "__main__":
    main()
