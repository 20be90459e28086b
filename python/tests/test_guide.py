"""The guide's Python blocks (docs/tutorials/python.md, and the README's tour): each page's run
in order, in one namespace, from a folder holding the repository's examples/ and models/, so the
guide cannot drift from the package. Its shell blocks are scripts/guide-test.sh's."""

import os
import re


def run_python_blocks(root, tmp_path, relative, at_least):
    """Runs the page's Python blocks in order in one namespace."""
    page = (root / relative).read_text()
    blocks = re.findall(r"^```python\n(.*?)^```", page, flags=re.S | re.M)
    assert len(blocks) >= at_least, f"{relative} lost its Python blocks"
    for name in ("examples", "models"):
        (tmp_path / name).symlink_to(root / name)
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        namespace = {"__name__": "guide"}
        for k, code in enumerate(blocks, start=1):
            try:
                exec(compile(code, f"{relative} block {k}", "exec"), namespace)
            except Exception as e:  # noqa: BLE001 - say which block
                raise AssertionError(f"{relative}, block {k}: {e!r}\n{code}") from e
    finally:
        os.chdir(here)


def test_the_python_tutorial_runs(root, tmp_path, capsys):
    run_python_blocks(root, tmp_path, "docs/tutorials/python.md", 4)
    out = capsys.readouterr().out
    assert "largest joint error" in out


def test_the_readme_tour_runs(root, tmp_path, capsys):
    run_python_blocks(root, tmp_path, "README.md", 1)
    import deorbit

    undershoot, largest = (float(x) for x in capsys.readouterr().out.split())
    # The tour's k_d = 200 against the paper's 100: its first undershoot is eq. (57)'s for that
    # design, within the 4e-4 e_ss the default tolerance holds it to (measured: 4e-5 e_ss).
    d = deorbit.design(zeta_f=1.0, omega_nf=0.6, k_d=200.0, k_e=1e4, f_d=0.1)
    assert abs(undershoot - d["undershoot"]) < 4e-4 * d["e_ss"]
    assert undershoot < largest
