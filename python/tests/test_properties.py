"""Property-based tests of the Python API (hypothesis): hostile keys, values, arrays and
controllers give only the package's errors, `TypeError`, `ValueError` or `OverflowError` (and
`KeyError` from a lookup), never a Rust panic or another exception; a run that failed keeps
failing with the same error."""

import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import deorbit

ALLOWED = (deorbit.Error, TypeError, ValueError, OverflowError)
SETTINGS = settings(
    max_examples=120,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)


def key_paths(table: dict, prefix: str = "") -> list[str]:
    out = []
    for k, v in table.items():
        path = f"{prefix}{k}"
        out.append(path)
        if isinstance(v, dict):
            out += key_paths(v, path + ".")
    return out


PAPER = deorbit.Scenario.paper_planar()
KEYS = key_paths(tomllib.loads(PAPER.to_toml())) + [
    "controller.period", "controller.delay_periods", "controller.mass_scale",
    "controller.noise.force", "controller.noise.seed", "controller.joint_torque_limit",
    "controller.posture.frequency", "simulation.step_tolerance", "simulation.max_steps",
    "trajectory.impact_velocity", "design.a", "contact.hunt_crossley", "orbit.altitude",
]

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.sampled_from([0.0, -0.0, 1e-300, 5e-324, 1e300, -1e300, 1e30, 1e-30]),
)
values = st.recursive(
    st.one_of(numbers, st.booleans(), st.text(max_size=20), st.none()),
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=3)
    ),
    max_leaves=6,
)
keys = st.one_of(st.sampled_from(KEYS), st.text(max_size=30))


def short(s: deorbit.Scenario) -> None:
    try:
        s.set("simulation.duration", min(float(s.get("simulation.duration")), 101.0))
    except ALLOWED:
        pass


@SETTINGS
@given(edits=st.lists(st.tuples(keys, values), min_size=1, max_size=3))
def test_hostile_scenario_edits_are_refused_by_name_or_run(edits):
    s = deorbit.Scenario.paper_planar()
    for key, value in edits:
        before = s.to_toml()
        try:
            s.set(key, value)
        except ALLOWED:
            assert s.to_toml() == before, "a refused set leaves the scenario unchanged"
    short(s)
    try:
        sim = deorbit.Simulation(s)
    except ALLOWED:
        return
    try:
        for _ in range(3):
            sim.step()
    except ALLOWED as first:
        with pytest.raises(type(first)) as again:
            sim.step()
        assert str(again.value) == str(first)


arrays = st.one_of(
    st.lists(numbers, max_size=16).map(lambda v: np.array(v, dtype=float)),
    st.lists(st.floats(-1e3, 1e3), min_size=0, max_size=16),
    st.sampled_from([None, "q", 3.0, [[1.0, 2.0]], np.zeros((2, 3)), np.array(["a"])]),
)


@SETTINGS
@given(method=st.sampled_from(["mass_matrix", "bias", "jacobian", "jacobian_dot_times_u",
                               "forward_dynamics", "ee_pose", "momentum"]),
       args=st.lists(arrays, min_size=0, max_size=3))
def test_chaser_methods_take_any_arguments(method, args):
    chaser = PAPER.chaser()
    try:
        out = getattr(chaser, method)(*args)
    except ALLOWED:
        return
    outs = out.values() if isinstance(out, dict) else out if isinstance(out, tuple) else [out]
    assert all(np.all(np.isfinite(v)) for v in outs)


returns = st.one_of(
    arrays,
    st.lists(numbers, min_size=6, max_size=6),
    st.builds(lambda v: np.full(6, v), numbers),
    st.sampled_from([object(), {"a": 1}, b"bytes", np.zeros(6, dtype=complex)]),
)


@SETTINGS
@given(value=returns, when=st.sampled_from([0.0, 0.05, 0.3]))
def test_a_python_controller_returning_anything_fails_cleanly_and_stays_failed(value, when):
    s = deorbit.Scenario.paper_planar()
    s.set("simulation.duration", 101.0)
    s.set("controller.period", 0.1)

    def controller(m):
        return value if m["t"] >= when else np.zeros(6)

    sim = deorbit.Simulation(s, controller=controller)
    try:
        sim.run_until(1.0)
    except ALLOWED as first:
        for _ in range(2):
            with pytest.raises(type(first)) as again:
                sim.step()
            assert str(again.value) == str(first)
