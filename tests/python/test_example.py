"""examples/python/pick_and_pour.py on the demonstrations of a tiny rlfd_pick_and_pour run: it learns the same
model as the C++ pipeline (to rounding), the controller avoids the obstacle the baseline hits, the figure is a PNG."""

import os
import subprocess
import sys

import pytest

from conftest import optional_module

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_the_pick_and_pour_script(tmp_path):
    exe = os.environ.get("RLFD_PICK_AND_POUR", "")
    if not exe or not os.path.exists(exe):
        pytest.skip("rlfd_pick_and_pour is not built (RLFD_BUILD_EXAMPLES=ON builds it)")
    optional_module("matplotlib", "the example's figure")
    run = tmp_path / "run"
    subprocess.run([exe, "--scenario", "generalisation", "--trials", "1", "--controller", "paper", "--dt", "0.01",
                    "--cycles", "none", "--jobs", "2", "--out", str(run)], check=True, stdout=subprocess.DEVNULL)
    figure = tmp_path / "figure.png"
    p = subprocess.run([sys.executable, os.path.join(ROOT, "examples", "python", "pick_and_pour.py"), str(run),
                        "--out", str(figure)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True)
    assert p.returncode == 0, p.stderr
    lines = {line.split()[0]: line for line in p.stdout.splitlines() if line}
    model_line = lines["the"]
    assert "means within" in model_line, "the script learned another K than the C++ pipeline: " + model_line
    means = float(model_line.split("means within ")[1].split(",")[0])
    assert means < 1e-9, model_line
    assert "collisions 0," in lines["paper"]
    assert "collisions 0," not in lines["no-avoidance"]
    with open(figure, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
