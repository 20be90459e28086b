"""The paper's planar example from Python, with a matplotlib figure of the contact phase.

Run: python examples/python/paper_example.py [OUT.png]   (needs matplotlib)
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import deorbit  # noqa: E402

scenario = deorbit.Scenario.paper_planar()
result = deorbit.simulate(scenario, progress=True)
s, tr = result.summary, result.trace
print(f"contact {'lost' if s['contact_lost'] else 'kept'}; impact {s['impact_velocity']:.4e} m/s "
      f"(v_d {s['v_d']:.4e}); first undershoot {s['first_undershoot']:.4e} m "
      f"(eq. 57: {s['undershoot_eq57']:.4e}); steady state {s['steady_state_error']:.4e} m "
      f"(eq. 46: {s['e_ss']:.4e})")

t = tr["t"]
window = t >= s["contact_onset_time"] - 1.0
fig, ax = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
ax[0].plot(t[window], tr["contact_error"][window] * 1e6)
ax[0].axhline(s["e_ss"] * 1e6, ls="--", c="k", lw=0.8, label="e_ss (eq. 46)")
ax[0].set_ylabel("contact error (um)")
ax[0].legend()
ax[1].plot(t[window], tr["f_ext"][window], label="F_ext")
ax[1].plot(t[window], tr["f_des"][window], label="F_des")
ax[1].set_ylabel("force (N)")
ax[1].legend()
for name in ["base_force_x", "base_force_y", "base_torque_z"]:
    ax[2].plot(t[window], tr[name][window], label=name)
ax[2].set_ylabel("base wrench (N, N m)")
ax[2].set_xlabel("t (s)")
ax[2].legend()
fig.suptitle("Paper example: contact phase (deorbit from Python)")
out = sys.argv[1] if len(sys.argv) > 1 else "paper_example.png"
fig.savefig(out, dpi=110)
print(f"wrote {out}")
