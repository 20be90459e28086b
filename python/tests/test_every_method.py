"""Issue 27: no Rust panic reaches Python. Every public function and method of the package is
called with hostile arguments; only deorbit.Error subclasses, TypeError, ValueError,
OverflowError and, from `Scenario.get` of a key the file does not set, KeyError (as a dict
answers) may come out; a pyo3 PanicException is a BaseException and fails the test."""

import itertools
import math

import numpy as np
import pytest

import deorbit

ALLOWED = (deorbit.Error, TypeError, ValueError, OverflowError, KeyError)

# Values of every kind a careless or hostile caller passes.
HOSTILE = [
    None, 0, -1, 2**70, -(2**70), math.nan, math.inf, -math.inf, 1e300, 1e-320, "", "x" * 10_000,
    "\x1b[31m", b"bytes", [], [math.nan], [1e300] * 13, [[1.0]], {}, {"a": 1}, object(),
    np.array([]), np.full(13, np.nan), np.full(6, np.inf), np.zeros((3, 3)), np.zeros(13, dtype=np.int8),
    np.zeros(10_000), True,
]


def call(f, *args, **kwargs):
    """Calls f and returns what came out: None, or the exception (any BaseException but the
    ones a test run needs)."""
    try:
        f(*args, **kwargs)
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as e:  # noqa: BLE001 - a PanicException is what this looks for
        return e
    return None


def assert_clean(e, what):
    assert e is None or isinstance(e, ALLOWED), f"{what}: {type(e).__module__}.{type(e).__name__}: {e}"


def chasers():
    yield deorbit.Chaser.builtin("planar_table1", root="planar", ee="end_effector")
    yield deorbit.Chaser.builtin("ur5_on_base", root="free", ee="tool0")


@pytest.mark.parametrize("method", ["mass_matrix", "bias", "jacobian", "jacobian_dot_times_u",
                                    "forward_dynamics", "ee_pose", "momentum"])
def test_chaser_methods_take_any_arguments_without_panicking(method):
    for c in chasers():
        f = getattr(c, method)
        good_q = np.zeros(c.nq)
        if c.nq == 13 or c.nq > c.nv:
            good_q[6] = 1.0 if c.nq > c.nv else 0.0
        for a in HOSTILE:
            assert_clean(call(f, a), f"{method}({a!r:.40})")
            assert_clean(call(f, good_q, a), f"{method}(q, {a!r:.40})")
            assert_clean(call(f, a, a), f"{method}({a!r:.40}, same)")
        for a, b in itertools.product([1e300, -1e300, math.nan], repeat=2):
            q = np.full(c.nq, a)
            u = np.full(c.nv, b)
            assert_clean(call(f, q, u), f"{method}(q = {a}, u = {b})")


def test_constructors_and_module_functions_take_any_arguments_without_panicking():
    for a in HOSTILE:
        for f in [deorbit.Chaser.from_urdf, deorbit.Scenario.load, deorbit.Scenario.from_toml]:
            assert_clean(call(f, a), f"{f.__qualname__}({a!r:.40})")
        assert_clean(call(deorbit.Chaser.builtin, a), f"builtin({a!r:.40})")
        assert_clean(call(deorbit.Chaser.builtin, "planar_table1", root=a), f"builtin(root={a!r:.40})")
        assert_clean(call(deorbit.Chaser.builtin, "ur5_on_base", ee=a), f"builtin(ee={a!r:.40})")
        for key in ["zeta_f", "omega_nf", "k_d", "k_e", "f_d"]:
            assert_clean(call(deorbit.design, **{key: a}), f"design({key}={a!r:.40})")
        assert_clean(call(deorbit.simulate, a), f"simulate({a!r:.40})")
        assert_clean(call(deorbit.design_robust, a), f"design_robust({a!r:.40})")
        assert_clean(call(deorbit.design_robust, "no_such_set.toml", out=a, samples=a),
                     f"design_robust(out = samples = {a!r:.40})")
        assert_clean(call(deorbit.Simulation, a), f"Simulation({a!r:.40})")
        assert_clean(call(deorbit.Scenario.from_toml, "name = 'x'", base_dir=a), f"from_toml(base_dir={a!r:.40})")


def test_scenario_set_and_get_take_any_key_and_value_without_panicking():
    s = deorbit.Scenario.paper_planar()
    keys = ["design.k_d", "design", "controller.period", "controller.posture.enabled", "simulation.duration",
            "target.position", "chaser.initial.q", "orbit.altitude", "name", "x" * 1000, ".", "a..b",
            "design.k_d.x", "target.position[0]"]
    for k, v in itertools.product(keys, HOSTILE):
        assert_clean(call(s.set, k, v), f"set({k!r:.40}, {v!r:.40})")
        assert_clean(call(s.get, k), f"get({k!r:.40})")
    for v in HOSTILE:
        assert_clean(call(s.set, v, 1.0), f"set({v!r:.40}, 1.0)")
        assert_clean(call(s.get, v), f"get({v!r:.40})")
    # Every refused change left the scenario as it was; set back what was accepted, and the
    # scenario still runs.
    s.set("design.k_d", 100.0)
    s.set("name", "paper_planar")
    s.set("controller.posture.enabled", False)
    s.set("simulation.duration", 130.0)
    assert s.to_toml() == deorbit.Scenario.paper_planar().to_toml()
    assert deorbit.simulate(s, trace=False).summary["contact_made"]


def test_a_simulation_takes_any_arguments_and_controller_output_without_panicking():
    s = deorbit.Scenario.paper_planar()
    s.set("simulation.duration", 1.0)
    s.set("controller.period", 0.01)
    for a in HOSTILE:
        sim = deorbit.Simulation(s)
        assert_clean(call(sim.run_until, a), f"run_until({a!r:.40})")
        for name in ["step", "state", "summary", "command", "time", "end_time", "steps", "finished", "in_contact"]:
            attr = getattr(sim, name)
            assert_clean(call(attr) if callable(attr) else None, f"{name}() after run_until({a!r:.40})")
        # A controller that returns anything: the run fails with an allowed error, never a panic,
        # and keeps failing the same way.
        bad = deorbit.Simulation(s, controller=lambda m, a=a: a)
        first = call(bad.step)
        assert_clean(first, f"controller returning {a!r:.40}")
        assert_clean(call(bad.step), f"second step after a controller returning {a!r:.40}")
        assert_clean(call(bad.run_until, 0.5), f"run_until after a controller returning {a!r:.40}")
