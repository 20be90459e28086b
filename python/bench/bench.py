"""Per-call costs from Python (a benchmark, not a test): `Chaser.mass_matrix` on the UR5 on its
spacecraft bus, side by side with Pinocchio's `crba` on the same URDF with a free-flyer root
(when `pin` is installed), and a whole `simulate` of the paper's example.

Run: python python/bench/bench.py   (medians of repeated timings; quote them with the machine)
"""

import pathlib
import statistics
import time

import numpy as np

import deorbit

ROOT = pathlib.Path(__file__).resolve().parents[2]


def per_call(f, n=20000, repeats=7):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            f()
        times.append((time.perf_counter() - t0) / n)
    return statistics.median(times)


def main():
    ur5 = deorbit.Chaser.builtin("ur5_on_base", "free", "tool0")
    rng = np.random.default_rng(1)
    q = rng.normal(size=ur5.nq)
    q[3:7] /= np.linalg.norm(q[3:7])
    print(f"deorbit Chaser.mass_matrix (UR5 on bus, nv = {ur5.nv}): {per_call(lambda: ur5.mass_matrix(q)) * 1e6:.3f} us per call")
    try:
        import pinocchio as pin
    except ImportError:
        print("pinocchio not installed (pip install pin): no side-by-side figure")
    else:
        model = pin.buildModelFromUrdf(str(ROOT / "models/example-robot-data/ur5_robot.urdf"), pin.JointModelFreeFlyer())
        data = model.createData()
        qp = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        print(f"pinocchio crba (UR5 URDF, free flyer, nv = {model.nv}): {per_call(lambda: pin.crba(model, data, qp)) * 1e6:.3f} us per call")
    paper = deorbit.Scenario.paper_planar()
    sim = per_call(lambda: deorbit.simulate(paper), n=20, repeats=7)
    print(f"deorbit.simulate(paper example, with trace): {sim * 1e3:.2f} ms per run")
    sim_nt = per_call(lambda: deorbit.simulate(paper, trace=False), n=20, repeats=7)
    print(f"deorbit.simulate(paper example, no trace): {sim_nt * 1e3:.2f} ms per run")


if __name__ == "__main__":
    main()
