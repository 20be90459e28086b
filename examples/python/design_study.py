"""A small design study: the impedance stiffness k_d against the contact phase, from the
closed forms (`deorbit.design`) and from full simulations of the paper's example.

Run: python examples/python/design_study.py
"""

import deorbit

print(f"{'k_d':>8} {'e_ss (eq.46)':>14} {'e_ss (sim)':>14} {'undershoot (eq.57)':>19} "
      f"{'undershoot (sim)':>17} {'v_max/v_d':>10} {'kept':>5}")
for k_d in [25.0, 50.0, 100.0, 200.0, 400.0]:
    d = deorbit.design(zeta_f=1.0, omega_nf=0.6, k_d=k_d, k_e=1e4, f_d=0.1)
    s = deorbit.Scenario.paper_planar()
    s.set("design.k_d", k_d)
    r = deorbit.simulate(s, trace=False).summary
    ratio = d["v_max"] / d["v_d"] if d["v_max"] else float("inf")
    print(f"{k_d:8.0f} {d['e_ss']:14.4e} {r['steady_state_error']:14.4e} {d['undershoot']:19.4e} "
          f"{r['first_undershoot']:17.4e} {ratio:10.2f} {str(not r['contact_lost']):>5}")
