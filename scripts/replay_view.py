"""A viewer layout for a deorbit replay with the camera placed, saved as a Rerun blueprint (.rbl).

deorbit writes its layout into every recording, but the Rust SDK cannot place the 3-D camera;
this script (rerun-sdk's Python blueprint API) adds that, for screenshots and for users who want
a fixed view:

    python scripts/replay_view.py view.rbl --eye -0.9 3.2 1.5 --look -0.9 0 0 --joints 6
    rerun out/replay.rrd view.rbl
"""

import argparse

import rerun.blueprint as rrb


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", help="the blueprint file to write (.rbl)")
    p.add_argument("--eye", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"))
    p.add_argument("--look", nargs=3, type=float, default=[0.0, 0.0, 0.0], metavar=("X", "Y", "Z"))
    p.add_argument("--up", nargs=3, type=float, default=[0.0, 0.0, 1.0], metavar=("X", "Y", "Z"))
    p.add_argument("--no-base", action="store_true", help="a fixed root: no base wrench plots")
    p.add_argument("--name", default="deorbit replay")
    a = p.parse_args()
    plots = [
        rrb.TimeSeriesView(origin="plots/contact_error", name="contact error (um)"),
        rrb.TimeSeriesView(origin="plots/force", name="contact and desired force (N)"),
        rrb.TimeSeriesView(origin="plots/joint_torques", name="joint torques"),
    ]
    if not a.no_base:
        plots += [
            rrb.TimeSeriesView(origin="plots/base_force", name="base force (N)"),
            rrb.TimeSeriesView(origin="plots/base_torque", name="base torque (N m)"),
        ]
    plots += [
        rrb.TimeSeriesView(origin="plots/tracking_error", name="tracking error (m)"),
        rrb.TimeSeriesView(origin="plots/w_condition", name="W condition"),
    ]
    view = rrb.Spatial3DView(
        origin="world",
        name=a.name,
        eye_controls=rrb.EyeControls3D(position=a.eye, look_target=a.look, eye_up=a.up),
    )
    bp = rrb.Blueprint(
        rrb.Horizontal(view, rrb.Vertical(*plots), column_shares=[0.62, 0.38]),
        rrb.TimePanel(timeline="time", play_state="following"),
        collapse_panels=True,
    )
    bp.save("deorbit", a.out)


if __name__ == "__main__":
    main()
