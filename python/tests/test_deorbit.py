"""The Python package against the CLI's contracts and the Rust engine."""

import csv
import json
import threading

import numpy as np
import pytest

import deorbit
from conftest import run_cli


def short_paper(duration: float = 102.0) -> deorbit.Scenario:
    s = deorbit.Scenario.paper_planar()
    s.set("simulation.duration", duration)
    return s


# --- design and scenarios ---------------------------------------------------------------


def test_design_equals_the_cli_json(cli):
    py = deorbit.design(zeta_f=0.8, omega_nf=1.0, k_d=200.0, k_e=5e4, f_d=0.5)
    out = run_cli(cli, "design", "--zeta-f", "0.8", "--omega-nf", "1.0", "--k-d", "200",
                  "--k-e", "5e4", "--f-d", "0.5", "--json")
    assert py == json.loads(out.stdout)


def test_the_module_holds_only_its_api():
    """The package's public names are its API (``__all__``): no stray ``typing`` or ``sys``."""
    public = {a for a in dir(deorbit) if not a.startswith("_")}
    assert public == set(deorbit.__all__), public ^ set(deorbit.__all__)
    for name in deorbit.__all__:
        thing = getattr(deorbit, name)
        assert thing.__doc__, f"{name} has no docstring"
        if isinstance(thing, type) and not issubclass(thing, BaseException):
            for m in (m for m in dir(thing) if not m.startswith("_")):
                assert (getattr(thing, m).__doc__ or "").strip(), f"{name}.{m} has no docstring"


def test_design_robust_equals_the_cli(cli, root, tmp_path):
    """The robust design of a small set (the paper's example, k_e and the impact velocity
    uncertain): the dict equals the CLI's robust.json but for the wall times."""
    scenario = root / "examples" / "paper_planar.toml"
    set_file = tmp_path / "set.toml"
    set_file.write_text(
        f'scenario = "{scenario}"\n'
        '[uncertain]\n"contact.k_e" = { scale = [0.8, 1.2] }\n'
        'impact_velocity = { ratio = [0.8, 1.2] }\n'
        '[design]\nimpact_velocity = [1e-6, 2e-5]\n'
    )
    py = deorbit.design_robust(str(set_file), out=str(tmp_path / "py"), samples=3)
    run_cli(cli, "design", "--robust", str(set_file), "--out", str(tmp_path / "cli"), "--samples", "3")
    cli_json = json.loads((tmp_path / "cli" / "robust.json").read_text())

    def timeless(v):
        if isinstance(v, dict):
            return {k: timeless(x) for k, x in v.items() if k != "wall_time_s"}
        return v
    assert timeless(py) == timeless(cli_json)
    assert py["robust"]["runs"] == 4 + 3 and not py["robust"]["certified"]
    assert (tmp_path / "py" / "margins.svg").exists()
    with pytest.raises(deorbit.ScenarioError, match="set.toml: requirements.contact_by"):
        set_file.write_text(f'scenario = "{scenario}"\n[requirements]\ncontact_by = 10.0\n')
        deorbit.design_robust(str(set_file))


def test_scenario_round_trip_set_get_and_relative_paths(root):
    s = deorbit.Scenario.load(str(root / "examples" / "ur5_spatial.toml"))
    assert s.name == "ur5_spatial"
    text = s.to_toml()
    # Relative URDF paths resolve against base_dir.
    again = deorbit.Scenario.from_toml(text, base_dir=str(root / "examples"))
    assert again.to_toml() == text
    again.set("design.k_d", 200.0)
    assert again.get("design.k_d") == 200.0
    again.set("controller.posture", {"enabled": False})
    assert again.get("controller.posture.enabled") is False
    with pytest.raises(KeyError):
        again.get("controller.period")
    with pytest.raises(deorbit.ScenarioError, match="chaser.arm.urdf"):
        deorbit.Scenario.from_toml(text, base_dir=str(root))


def test_a_refused_set_names_the_key_and_leaves_the_scenario_unchanged():
    s = deorbit.Scenario.paper_planar()
    before = s.to_toml()
    with pytest.raises(deorbit.ScenarioError, match="design.k_d"):
        s.set("design.k_d", -100.0)
    with pytest.raises(deorbit.ScenarioError, match="unknown field `k_dd`"):
        s.set("design.k_dd", 1.0)
    with pytest.raises(deorbit.ScenarioError, match="simulation.duration"):
        s.set("simulation.duration", float("nan"))
    assert s.to_toml() == before


# --- simulate against `deorbit simulate` ---------------------------------------------------


def test_simulate_equals_the_cli_field_by_field_and_the_trace_equals_the_csv(cli, tmp_path):
    s = short_paper()
    path = tmp_path / "paper.toml"
    path.write_text(s.to_toml())
    run_cli(cli, "simulate", str(path), "--out", str(tmp_path / "out"))
    cli_summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    r = deorbit.simulate(deorbit.Scenario.load(str(path)))
    assert set(r.summary) == set(cli_summary)
    for k, v in cli_summary.items():
        if k != "wall_time_s":
            assert r.summary[k] == v, k
    with open(tmp_path / "out" / "traces.csv") as f:
        rows = list(csv.reader(f))
    header, values = rows[0], np.array(rows[1:], dtype=float)
    assert r.trace.columns == header
    assert len(r.trace) == values.shape[0] > 1000
    for j, name in enumerate(header):
        np.testing.assert_array_equal(r.trace[name], values[:, j], err_msg=name)


def test_no_trace_and_a_missing_column():
    r = deorbit.simulate(short_paper(), trace=False)
    assert len(r.trace) == 0 and r.summary["contact_made"]
    with pytest.raises(KeyError, match="no such trace column"):
        r.trace["nope"]


def test_to_pandas_is_a_dataframe_or_a_clear_import_error():
    r = deorbit.simulate(short_paper(101.0))
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="needs pandas"):
            r.trace.to_pandas()
    else:
        df = r.trace.to_pandas()
        assert list(df.columns) == r.trace.columns


def test_progress_shows_the_simulated_time(capsys):
    r = deorbit.simulate(short_paper(), trace=False, progress=True)
    assert r.summary["contact_made"]
    err = capsys.readouterr().err
    # A 102 s run takes milliseconds: the display still ends at the run's end time (a plain line
    # without tqdm, as in CI; tqdm's bar otherwise).
    try:
        import tqdm  # noqa: F401
    except ImportError:
        assert err.rstrip().endswith("simulating: t = 102.0 / 102 s"), repr(err)
    else:
        assert "102" in err, repr(err)


# --- stepping and your own controller -------------------------------------------------------


def test_stepping_gives_the_same_summary_as_simulate():
    s = short_paper()
    sim = deorbit.Simulation(s)
    onset = None
    while (step := sim.step()) is not None:
        if step["event"] is not None and step["event"]["kind"] == "onset":
            onset = step["event"]
    whole = deorbit.simulate(s, trace=False).summary
    stepped = sim.summary()
    for k in whole:
        if k != "wall_time_s":
            assert stepped[k] == whole[k], k
    assert onset["impact_velocity"] == whole["impact_velocity"]
    assert sim.finished and sim.time == whole["end_time"]


def test_run_until_stops_at_a_step_end_past_the_time():
    sim = deorbit.Simulation(short_paper())
    t = sim.run_until(50.0)
    assert 50.0 <= t < 50.6 and not sim.in_contact
    state = sim.state
    assert state["q"].shape == (6,) and state["u"].shape == (6,)
    assert sim.command.shape == (6,)


def pd_scenario() -> deorbit.Scenario:
    s = deorbit.Scenario.paper_planar()
    s.set("simulation.duration", 20.0)
    s.set("controller.period", 0.01)
    return s


def test_a_python_pd_law_reproduces_the_same_law_in_rust_to_round_off():
    s = pd_scenario()
    q_ref = np.array([-0.2, 2.3, 0.1])
    kp, kd = 30.0, 60.0

    def pd(m):
        tau = kp * (q_ref - m["q"][3:]) - kd * m["u"][3:]
        return np.concatenate([np.zeros(3), tau])

    py = deorbit.Simulation(s, controller=pd)
    # The Rust reference is a test fixture: the tests' wheel is built with the `test-fixtures`
    # feature (.ci/run), a user's is not.
    rust = deorbit._deorbit.joint_pd_simulation(s, kp, kd, q_ref)
    py.run_until(20.0)
    rust.run_until(20.0)
    a, b = py.state, rust.state
    moved = np.max(np.abs(a["q"] - deorbit.Simulation(s).state["q"]))
    assert moved > 1e-3  # the law did something
    np.testing.assert_allclose(a["q"], b["q"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(a["u"], b["u"], rtol=0, atol=1e-12)


def test_a_python_controller_needs_a_control_period_and_its_exceptions_propagate():
    with pytest.raises(deorbit.ScenarioError, match="controller.period"):
        deorbit.Simulation(short_paper(), controller=lambda m: np.zeros(6))

    def broken(m):
        return 1 / 0

    sim = deorbit.Simulation(pd_scenario(), controller=broken)
    with pytest.raises(ZeroDivisionError):
        sim.step()
    sim = deorbit.Simulation(pd_scenario(), controller=lambda m: np.zeros(5))
    with pytest.raises(ValueError, match="6 entries"):
        sim.step()


# --- errors -----------------------------------------------------------------------------------


def test_every_exception_class_is_raised_and_derives_from_error(root, tmp_path):
    with pytest.raises(deorbit.ScenarioError) as e:
        deorbit.Scenario.from_toml("name = 1")
    assert isinstance(e.value, deorbit.Error)
    with pytest.raises(deorbit.ModelError) as e:
        deorbit.Chaser.from_urdf(str(tmp_path / "missing.urdf"), "free")
    assert isinstance(e.value, deorbit.Error)
    s = short_paper()
    s.set("simulation.max_steps", 300)
    with pytest.raises(deorbit.SimulationError, match="simulation.max_steps") as e:
        deorbit.simulate(s)
    assert isinstance(e.value, deorbit.Error)
    with pytest.raises(deorbit.ScenarioError):
        deorbit.design(k_d=-1.0)


def test_wrong_shapes_and_dtypes_are_value_errors():
    c = deorbit.Chaser.builtin("ur5_on_base", "free", "tool0")
    with pytest.raises(ValueError, match="13 entries, got 3"):
        c.mass_matrix(np.zeros(3))
    with pytest.raises(ValueError, match="1-D array"):
        c.mass_matrix(np.zeros((13, 1)))
    with pytest.raises(ValueError, match="1-D array"):
        c.mass_matrix(["a"] * 13)
    q = np.zeros(13)  # a zero quaternion is not a configuration
    with pytest.raises(deorbit.ModelError, match="quaternion"):
        c.mass_matrix(q)


# --- Chaser against `deorbit inspect --state` ------------------------------------------------


def chaser_cases(root):
    rng = np.random.default_rng(7)
    arm7 = deorbit.Chaser.from_urdf(str(root / "models" / "arm7.urdf"), "free", "arm7_tool")
    ur5 = deorbit.Chaser.builtin("ur5_on_base", "free", "tool0")
    for c, args in [
        (arm7, ["--urdf", str(root / "models" / "arm7.urdf"), "--root", "free", "--ee", "arm7_tool"]),
        (ur5, ["--model", "ur5_on_base", "--root", "free", "--ee", "tool0"]),
    ]:
        for _ in range(2):
            q = rng.normal(size=c.nq)
            q[3:7] /= np.linalg.norm(q[3:7])
            u = rng.normal(size=c.nv)
            tau = rng.normal(size=c.nv - 6)
            wrench = rng.normal(size=6)
            yield c, args, q, u, tau, wrench


def test_chaser_arrays_equal_inspect_state(cli, root, tmp_path):
    for i, (c, args, q, u, tau, wrench) in enumerate(chaser_cases(root)):
        state = tmp_path / f"state{i}.json"
        state.write_text(json.dumps({"q": q.tolist(), "u": u.tolist(), "tau": tau.tolist(),
                                     "base_wrench": wrench.tolist()}))
        ref = json.loads(run_cli(cli, "inspect", *args, "--state", str(state)).stdout)
        close = lambda a, b: np.testing.assert_allclose(a, np.array(b), rtol=1e-13, atol=1e-13)
        close(c.mass_matrix(q), ref["H"])
        close(c.bias(q, u), ref["c"])
        close(c.jacobian(q), ref["J_v"])
        close(c.jacobian_dot_times_u(q, u), ref["J_dot_u"])
        close(c.forward_dynamics(q, u, tau, wrench), ref["u_dot"])
        p, quat = c.ee_pose(q)
        close(p, ref["ee_position"])
        close(quat, ref["ee_quaternion_wxyz"])
        m = c.momentum(q, u)
        for k in ["com", "linear_momentum", "angular_momentum"]:
            close(m[k], ref[k])
        close(m["kinetic_energy"], ref["kinetic_energy"])


def test_a_scenarios_chaser_has_its_end_effector_frame(root):
    s = deorbit.Scenario.load(str(root / "examples" / "kinova_spatial.toml"))
    c = s.chaser()
    q = np.zeros(c.nq)
    q[3] = 1.0
    assert c.jacobian(q).shape == (6, 12)
    assert deorbit.Chaser.builtin("planar_table1", "planar").nv == 6
    with pytest.raises(deorbit.ModelError, match="ee="):
        deorbit.Chaser.builtin("planar_table1", "planar").jacobian(np.zeros(6))


# --- the GIL ----------------------------------------------------------------------------------


def test_other_threads_run_while_a_simulation_does():
    s = deorbit.Scenario.paper_planar()
    s.set("simulation.duration", 400.0)
    count = 0
    done = threading.Event()

    def spin():
        nonlocal count
        while not done.is_set():
            count += 1

    t = threading.Thread(target=spin)
    t.start()
    try:
        before = count
        deorbit.simulate(s, trace=False)
        during = count - before
    finally:
        done.set()
        t.join()
    assert during > 10_000, during


# --- in orbit ----------------------------------------------------------------------------------


def test_an_orbit_run_has_its_outcome_and_equals_the_cli(cli, root, tmp_path):
    s = deorbit.Scenario.load(str(root / "examples" / "leo_deorbit.toml"))
    s.set("simulation.duration", 330.0)
    s.set("simulation.trace_interval", 10.0)
    path = tmp_path / "leo.toml"
    path.write_text(s.to_toml())
    # The URDF path is relative to the example's folder.
    r = deorbit.simulate(deorbit.Scenario.from_toml(s.to_toml(), base_dir=str(root / "examples")))
    o = r.summary["orbit"]
    assert o["delta_v_lvlh"][1] < 0 < o["delta_v"]
    assert abs(o["delta_v"] - 2.0 * 300.0 / 100.0) < 0.01 * o["delta_v"]
    assert o["final"]["perigee_altitude"] < o["initial"]["perigee_altitude"]
    assert "orbit_perigee_altitude" in r.trace.columns
    run_cli(cli, "simulate", str(root / "examples" / "leo_deorbit.toml"), "--out", str(tmp_path / "full"))
    full = json.loads((tmp_path / "full" / "summary.json").read_text())
    assert full["orbit"]["within_5_years"] is True


# --- friction ----------------------------------------------------------------------------------


def test_friction_keys_columns_summary_and_state():
    s = deorbit.Scenario.paper_planar()
    s.set("trajectory.push_angle_deg", 10.0)
    s.set("contact.mu_s", 0.5)  # a coefficient implies Coulomb friction
    s.set("contact.mu_k", 0.4)
    s.set("contact.friction", "coulomb")
    s.set("simulation.duration", 110.0)
    s.set("simulation.trace_interval", 0.5)
    r = deorbit.simulate(s)
    f = r.summary["friction"]
    assert f["sticks"] == f["slips"] == 1
    assert f["time_stuck"] > 9.0
    for c in ["friction_t1", "friction_limit", "slip_velocity_t1", "stuck"]:
        assert c in r.trace.columns
    stuck = r.trace["stuck"]
    assert stuck[-1] == 1.0
    assert abs(r.trace["friction_t1"][-1]) <= r.trace["friction_limit"][-1]
    sim = deorbit.Simulation(s)
    sim.run_until(105.0)
    st = sim.state
    assert st["friction_stuck"] is True
    assert len(st["friction_stretch"]) == 2 and st["friction_stretch"][1] == 0.0
    with pytest.raises(deorbit.ScenarioError, match="contact.mu_s"):
        t = deorbit.Scenario.paper_planar()
        t.set("contact.friction", "coulomb")
    frictionless = deorbit.simulate(deorbit.Scenario.paper_planar())
    assert "friction" not in frictionless.summary
    assert "friction_t1" not in frictionless.trace.columns
