"""Your own controller: a joint-space PD law written in Python drives deorbit's plant through
`Simulation`, sampled at 100 Hz (the base thrusters and wheels are left off). It holds the arm's
initial posture while the base floats; the plant's contact events and momentum bookkeeping are
the engine's.

Run: python examples/python/custom_pd.py
"""

import numpy as np

import deorbit

scenario = deorbit.Scenario.paper_planar()
scenario.set("controller.period", 0.01)
scenario.set("simulation.duration", 20.0)

q0 = deorbit.Simulation(scenario).state["q"]
q_ref = q0[3:] + np.array([0.1, -0.1, 0.05])  # a small posture change
kp, kd = 30.0, 60.0


def pd(m):
    """Joint torques kp (q_ref - q) - kd u; zero base wrench."""
    tau = kp * (q_ref - m["q"][3:]) - kd * m["u"][3:]
    return np.concatenate([np.zeros(3), tau])


sim = deorbit.Simulation(scenario, controller=pd)
for t in [1.0, 5.0, 10.0, 20.0]:
    sim.run_until(t)
    err = np.abs(q_ref - sim.state["q"][3:]).max()
    print(f"t = {sim.time:5.2f} s: largest joint error {err:.3e} rad, command {np.round(sim.command, 4)}")
