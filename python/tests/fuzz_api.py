"""The Python family of `cargo xtask fuzz --python PYTHON`: seeded random hostile calls of the
package's API, each classified. Not a pytest module (pytest collects `test_*.py` only); run as

    python fuzz_api.py --seed 1 --calls 2000

and it prints one JSON object: the number of calls, the count per class and the failures.

Classes:
- `clean`: the call returned, or raised `deorbit.Error`, `TypeError`, `ValueError`,
  `OverflowError` or (from a lookup) `KeyError`;
- `passed_through`: the user's own exception (from a controller or a progress callback) came out
  unchanged, as the docs say;
- `panic`: a pyo3 `PanicException` (a Rust panic reached Python);
- `other`: any other exception, or the user's exception changed on the way.

`panic` and `other` are failures. Runs are kept short (at most 1.5 s of simulated time after a
0.5 s approach), so a few thousand calls take a few minutes.
"""

import argparse
import json
import math
import random
import threading

import numpy as np

import deorbit

ALLOWED = (deorbit.Error, TypeError, ValueError, OverflowError, KeyError)


class UsersOwn(Exception):
    """What a hostile controller or callback raises: it must come out unchanged."""


def hostile(r: random.Random):
    """A value of any kind a careless or hostile caller passes."""
    pick = r.randrange(14)
    if pick == 0:
        return r.choice([None, True, 0, -1, 2**70, -(2**70), "", "x" * 5000, "\x1b[2J", b"\x00"])
    if pick == 1:
        return r.choice([math.nan, math.inf, -math.inf, 1e300, -1e300, 5e-324, 1e-30, -0.0])
    if pick == 2:
        return r.uniform(-1e6, 1e6)
    if pick == 3:
        return 10.0 ** r.uniform(-320, 308) * r.choice([-1, 1])
    if pick in (4, 5, 6):
        n = r.choice([0, 1, 2, 3, 6, 7, 9, 13, 100])
        a = np.array([r.choice([0.0, 1.0, math.nan, math.inf, 1e300, r.gauss(0, 1)]) for _ in range(n)])
        if pick == 6 and np.all(np.isfinite(a)):
            with np.errstate(over="ignore", invalid="ignore"):
                return a.astype(r.choice([np.float64, np.float32, np.int64]))
        return a
    if pick == 7:
        return np.zeros((r.randrange(4), r.randrange(4)))
    if pick == 8:
        return [hostile(r) for _ in range(r.randrange(4))]
    if pick == 9:
        return {r.choice(["a", "q", "u", "t"]): hostile(r) for _ in range(r.randrange(3))}
    if pick == 10:
        return object()
    if pick == 11:
        return r.choice(["planar_table1", "ur5_on_base", "kinova_on_base", "planar", "free", "fixed", "tool0"])
    if pick == 12:
        return r.choice(KEYS)
    return r.randrange(-3, 200)


KEYS = [
    "design.k_d", "design.zeta_f", "design.omega_nf", "design.f_d", "contact.k_e", "contact.l0",
    "controller.period", "controller.delay_periods", "controller.mass_scale", "controller.noise.force",
    "controller.joint_torque_limit", "controller.posture.enabled", "controller.target_mass_estimate",
    "simulation.duration", "simulation.step_tolerance", "simulation.max_steps", "trajectory.duration",
    "trajectory.impact_velocity", "target.mass", "target.position", "target.velocity", "target.normal",
    "chaser.initial.q", "orbit.altitude", "orbit.target_drag_area", "name", "design", "x" * 300, "a..b",
]

CHASER_METHODS = ["mass_matrix", "bias", "jacobian", "jacobian_dot_times_u", "forward_dynamics",
                  "ee_pose", "momentum"]
SIM_METHODS = ["step", "state", "summary", "command", "run_until"]


def short_scenario(r: random.Random) -> deorbit.Scenario:
    s = deorbit.Scenario.paper_planar()
    s.set("trajectory.duration", 0.5)
    s.set("simulation.duration", r.choice([0.6, 1.0, 2.0]))
    if r.random() < 0.7:
        s.set("controller.period", r.choice([0.001, 0.01, 0.05]))
    return s


def hostile_controller(r: random.Random, nv: int, holder: list):
    """A controller that returns garbage, raises, or reads its own running simulation (the one in
    `holder`), from some time on."""
    kind = r.randrange(5)
    start = r.uniform(0.0, 0.4)
    value = hostile(r)
    bad = r.choice([math.nan, math.inf, 1e300])

    def controller(m):
        if m["t"] < start:
            return np.zeros(nv)
        if kind == 0:
            return value
        if kind == 1:
            raise UsersOwn("the user's own")
        if kind == 2:
            return np.full(nv, bad)
        if kind == 3:
            holder[0].summary()
            holder[0].step()
        return np.zeros(nv)

    return controller


def one_call(r: random.Random, chasers, scenarios):
    """Draws one call and makes it: what it was, and the exception (or None)."""
    family = r.randrange(7)
    try:
        if family == 0:
            c = r.choice(chasers)
            m = r.choice(CHASER_METHODS)
            args = [hostile(r) for _ in range(r.randrange(4))]
            what = f"Chaser.{m}{tuple(type(a).__name__ for a in args)}"
            getattr(c, m)(*args)
        elif family == 1:
            s = r.choice(scenarios)
            k, v = (r.choice(KEYS) if r.random() < 0.8 else hostile(r)), hostile(r)
            what = f"Scenario.set({k!r:.40}, {type(v).__name__})"
            s.set(k, v)
            s.get(k)
        elif family == 2:
            text = deorbit.Scenario.paper_planar().to_toml()
            cut = r.randrange(len(text))
            text = text[:cut] + r.choice(["", "=", "[", "]]", "\x00", "nan", "1e999", "\n[[design]]\n"]) + text[cut + r.randrange(8):]
            what = f"Scenario.from_toml(text cut at {cut})"
            deorbit.Scenario.from_toml(text)
        elif family == 3:
            kw = {k: hostile(r) if r.random() < 0.4 else v for k, v in
                  dict(zeta_f=1.0, omega_nf=0.6, k_d=100.0, k_e=1e4, f_d=0.1).items()}
            what = f"design({', '.join(f'{k}={type(v).__name__}' for k, v in kw.items())})"
            deorbit.design(**kw)
        elif family == 4:
            s = short_scenario(r)
            sim = deorbit.Simulation(s)
            what = "Simulation.<methods>(hostile)"
            for _ in range(3):
                m = r.choice(SIM_METHODS)
                f = getattr(sim, m)
                try:
                    f(hostile(r)) if m == "run_until" else f()
                except ALLOWED:
                    pass
        elif family == 5:
            s = short_scenario(r)
            s.set("controller.period", 0.01)
            holder = [None]
            sim = deorbit.Simulation(s, controller=hostile_controller(r, 6, holder))
            holder[0] = sim
            what = "Simulation(controller=hostile).run_until, then step twice"
            first = None
            try:
                sim.run_until(r.choice([0.5, 1.0, math.inf, math.nan]))
            except (*ALLOWED, UsersOwn) as e:
                first = e
            # A failed run raises its error again: never a panic, never another exception.
            for _ in range(2):
                try:
                    sim.step()
                except (*ALLOWED, UsersOwn):
                    pass
                sim.summary()
            if first is not None:
                raise first
        else:
            s = short_scenario(r)
            sim = deorbit.Simulation(s)
            what = "Simulation shared by two threads"
            errors = []

            def stepper():
                try:
                    for _ in range(50):
                        sim.step()
                except ALLOWED:
                    pass
                except BaseException as e:  # noqa: BLE001 - a panic is what this looks for
                    errors.append(e)

            threads = [threading.Thread(target=stepper) for _ in range(2)]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            if errors:
                raise errors[0]
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as e:  # noqa: BLE001 - a PanicException is a BaseException
        return what, e
    return what, None


def classify(e) -> str:
    if e is None or isinstance(e, ALLOWED):
        return "clean"
    if isinstance(e, UsersOwn) and str(e) == "the user's own":
        return "passed_through"
    if type(e).__name__ == "PanicException":
        return "panic"
    return "other"


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--calls", type=int, default=1000)
    a = p.parse_args()
    r = random.Random(a.seed)
    chasers = [deorbit.Chaser.builtin("planar_table1", root="planar", ee="end_effector"),
               deorbit.Chaser.builtin("ur5_on_base", root="free", ee="tool0")]
    scenarios = [deorbit.Scenario.paper_planar() for _ in range(3)]
    counts, failures = {}, []
    for n in range(a.calls):
        what, e = one_call(r, chasers, scenarios)
        c = classify(e)
        counts[c] = counts.get(c, 0) + 1
        if c in ("panic", "other"):
            failures.append({"call": n, "input": what, "class": c, "error": f"{type(e).__name__}: {str(e)[:300]}"})
    print(json.dumps({"calls": a.calls, "seed": a.seed, "counts": counts, "failures": failures}))


if __name__ == "__main__":
    main()
