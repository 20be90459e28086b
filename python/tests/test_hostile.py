"""Hostile use of the Python API: failing controllers, threads, Ctrl-C and callbacks that raise.
No Rust panic may reach Python, and a failed run keeps its error."""

import _thread
import concurrent.futures
import signal
import threading
import time

import numpy as np
import pytest

import deorbit


def sampled(duration: float = 102.0, period: float = 0.1) -> deorbit.Scenario:
    s = deorbit.Scenario.paper_planar()
    s.set("simulation.duration", duration)
    s.set("controller.period", period)
    return s


def long_run() -> deorbit.Scenario:
    """The paper example pushed for long enough that a run takes seconds."""
    s = deorbit.Scenario.paper_planar()
    s.set("simulation.duration", 20000.0)
    return s


@pytest.mark.parametrize("value", [float("nan"), float("inf"), 1e300])
def test_a_controller_returning_garbage_fails_once_and_keeps_its_error(value):
    def garbage(m):
        return np.full(6, value) if m["t"] > 0.15 else np.zeros(6)

    sim = deorbit.Simulation(sampled(), controller=garbage)
    with pytest.raises(deorbit.SimulationError) as first:
        sim.run_until(50.0)
    text = str(first.value)
    print(text)
    if not np.isfinite(value):
        assert "the controller's command is not finite" in text and "t = 0.2" in text
    steps = sim.steps
    for _ in range(3):
        with pytest.raises(deorbit.SimulationError) as again:
            sim.step()
        assert str(again.value) == text
    assert sim.steps == steps
    # The failed run can still be read.
    assert np.isfinite(sim.time) and isinstance(sim.summary(), dict)


def test_a_controllers_own_exception_is_raised_again_by_every_later_call():
    calls = 0

    def broken(m):
        nonlocal calls
        calls += 1
        if m["t"] > 0.25:
            raise ZeroDivisionError("the user's own")
        return np.zeros(6)

    sim = deorbit.Simulation(sampled(), controller=broken)
    with pytest.raises(ZeroDivisionError, match="the user's own"):
        sim.run_until(10.0)
    before = calls
    for _ in range(2):
        with pytest.raises(ZeroDivisionError, match="the user's own"):
            sim.step()
    assert calls == before, "a failed run does not call its controller again"


def test_a_controller_that_reads_its_own_running_simulation_gets_a_clear_error():
    holder = {}

    def nosy(m):
        holder["sim"].time  # the Simulation is stepping: refused with a clear error
        return np.zeros(6)

    holder["sim"] = deorbit.Simulation(sampled(), controller=nosy)
    with pytest.raises(deorbit.SimulationError, match="in use"):
        holder["sim"].step()


def test_a_simulation_is_usable_from_other_threads_one_call_at_a_time():
    sim = deorbit.Simulation(short())
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        assert pool.submit(sim.run_until, 50.0).result() >= 50.0
        assert pool.submit(lambda: sim.time).result() >= 50.0
    # Two threads at once: one steps, the other is told it is in use (never a crash). The
    # run goes in short calls until the reader has met one (a loaded machine may not schedule
    # the reader during any one call), then to the end.
    seen = []

    def reader():
        started.set()
        while not done.is_set():
            try:
                seen.append(sim.time)
            except deorbit.SimulationError as e:
                assert "in use" in str(e)
                seen.append(None)

    started, done = threading.Event(), threading.Event()
    t = threading.Thread(target=reader)
    t.start()
    started.wait()
    try:
        while None not in seen and not sim.finished:
            sim.run_until(min(sim.time + 0.5, 104.0))
        sim.run_until(104.0)
    finally:
        done.set()
        t.join()
    assert None in seen, "the reader met the running call at least once"
    assert sim.finished or sim.time >= 104.0


def short() -> deorbit.Scenario:
    s = deorbit.Scenario.paper_planar()
    s.set("simulation.duration", 104.0)
    return s


def test_a_scenario_can_be_changed_while_another_thread_simulates_it():
    s = long_run()
    s.set("simulation.duration", 3000.0)
    out = {}
    t = threading.Thread(target=lambda: out.setdefault("r", deorbit.simulate(s, trace=False)))
    t.start()
    time.sleep(0.1)
    s.set("design.k_d", 150.0)  # no "Already borrowed": the run read the scenario at its start
    t.join()
    assert s.get("design.k_d") == 150.0
    assert out["r"].summary["end_time"] == pytest.approx(3000.0)
    assert out["r"].summary["k_d"] == 100.0


def interrupted_after(delay: float, run) -> float:
    """Seconds from Ctrl-C (sent `delay` s into `run`) to KeyboardInterrupt. Python's own SIGINT
    handler is installed for the call: a process started in the background by a shell without
    job control (as CI runs the tests) inherits SIGINT ignored, and then `interrupt_main` does
    nothing, as a real Ctrl-C would not reach it either."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return _interrupted_after(delay, run)
    finally:
        signal.signal(signal.SIGINT, previous)


def _interrupted_after(delay: float, run) -> float:
    sent = {}

    def ctrl_c():
        sent["t"] = time.perf_counter()
        _thread.interrupt_main()

    timer = threading.Timer(delay, ctrl_c)
    timer.start()
    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        run()
        pytest.fail(f"the run ended ({time.perf_counter() - start:.2f} s) before Ctrl-C")
    return time.perf_counter() - sent["t"]


def test_ctrl_c_stops_simulate_and_stepping_at_once():
    s = long_run()
    for run in (lambda: deorbit.simulate(s, trace=False),
                lambda: deorbit.Simulation(s).run_until(20000.0)):
        latency = interrupted_after(0.3, run)
        print(f"Ctrl-C raised {latency * 1e3:.0f} ms after it was sent")
        assert latency < 0.5


def test_a_progress_callback_that_raises_stops_the_run():
    # The progress display's callback (`progress=True`) is the extension's `callback`.
    calls = []

    def callback(t):
        calls.append(time.perf_counter())
        raise RuntimeError("stop here")

    start = time.perf_counter()
    with pytest.raises(RuntimeError, match="stop here"):
        deorbit._deorbit.simulate(long_run(), False, callback)
    assert len(calls) == 1 and calls[0] - start < 1.0
    assert time.perf_counter() - calls[0] < 0.1


def test_chaser_refuses_a_state_whose_figures_are_not_finite():
    chaser = deorbit.Scenario.paper_planar().chaser()
    huge = np.full(chaser.nq, 1e300)
    fast = np.full(chaser.nv, 1e300)
    calls = {
        "mass_matrix": lambda: chaser.mass_matrix(huge),
        "bias": lambda: chaser.bias(np.zeros(chaser.nq), fast),
        "jacobian": lambda: chaser.jacobian(huge),
        "jacobian_dot_times_u": lambda: chaser.jacobian_dot_times_u(np.zeros(chaser.nq), fast),
        "forward_dynamics": lambda: chaser.forward_dynamics(np.zeros(chaser.nq), fast),
        "ee_pose": lambda: chaser.ee_pose(huge),
        "momentum": lambda: chaser.momentum(np.zeros(chaser.nq), fast),
    }
    refused = []
    for name, call in calls.items():
        try:
            out = call()
        except deorbit.ModelError as e:
            assert "is not finite at this state" in str(e), e
            refused.append(name)
            continue
        values = out.values() if isinstance(out, dict) else out if isinstance(out, tuple) else [out]
        assert all(np.all(np.isfinite(v)) for v in values), (name, out)
    print("refused:", refused)
    assert {"bias", "forward_dynamics", "momentum"} <= set(refused)
