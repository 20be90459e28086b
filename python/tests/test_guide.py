"""The guide's Python blocks (docs/tutorials/python.md): run in order, in one namespace, from a
folder holding the repository's examples/ and models/, so the guide cannot drift from the
package. Its shell blocks are scripts/guide-test.sh's."""

import os
import re


def test_the_python_tutorial_runs(root, tmp_path, capsys):
    page = (root / "docs" / "tutorials" / "python.md").read_text()
    blocks = re.findall(r"^```python\n(.*?)^```", page, flags=re.S | re.M)
    assert len(blocks) >= 4, "the tutorial lost its Python blocks"
    for name in ("examples", "models"):
        (tmp_path / name).symlink_to(root / name)
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        namespace = {"__name__": "guide"}
        for k, code in enumerate(blocks, start=1):
            try:
                exec(compile(code, f"python.md block {k}", "exec"), namespace)
            except Exception as e:  # noqa: BLE001 - say which block
                raise AssertionError(f"docs/tutorials/python.md, block {k}: {e!r}\n{code}") from e
    finally:
        os.chdir(here)
    out = capsys.readouterr().out
    assert "largest joint error" in out
