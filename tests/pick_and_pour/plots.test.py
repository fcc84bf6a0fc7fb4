#!/usr/bin/env python3
"""The pick-and-pour figures: runs rlfd_pick_and_pour with tiny settings (two short trials per scenario),
then examples/pick_and_pour/plot_figures.py on its output, and checks that every figure is written and is
a valid, non-empty image; then that a missing or malformed input file is refused with one line naming it.

    plots.test.py PICK_AND_POUR_EXECUTABLE PLOT_SCRIPT WORK_DIR

Without NumPy, Matplotlib or Pillow the test prints RLFD_PLOTS_SKIPPED and exits 0 (CTest reports it as
skipped), unless RLFD_REQUIRE_PLOTS=1 (CI), where it fails.
"""

import os
import shutil
import subprocess
import sys

FIGURES = ["fig5_alignment.png", "fig6_components.png", "fig7_tube.png", "fig9_avoidance.png",
           "success_vs_speed.png", "avoidance.gif"]


def fail(msg):
    sys.stderr.write("FAILED: %s\n" % msg)
    sys.exit(1)


def main():
    if len(sys.argv) != 4:
        fail("usage: plots.test.py PICK_AND_POUR_EXECUTABLE PLOT_SCRIPT WORK_DIR")
    exe, script, work = sys.argv[1:]
    try:
        import numpy  # noqa: F401
        import matplotlib  # noqa: F401
        from PIL import Image
    except ImportError as e:
        if os.environ.get("RLFD_REQUIRE_PLOTS") == "1":
            fail("RLFD_REQUIRE_PLOTS=1 but %s cannot import the plotting modules: %s" % (sys.executable, e))
        print("RLFD_PLOTS_SKIPPED: %s cannot import NumPy, Matplotlib and Pillow (%s); on Debian: "
              "apt-get install python3-numpy python3-matplotlib python3-pil (scripts/deps)" % (sys.executable, e))
        return 0

    if os.path.isdir(work):
        shutil.rmtree(work)
    os.makedirs(work)
    run = os.path.join(work, "run")
    cmd = [exe, "--scenario", "generalisation,null-space,crossing", "--trials", "2", "--dt", "0.01", "--jobs", "2",
           "--out", run]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True)
    if p.returncode != 0:
        fail("%s exited with %d: %s" % (" ".join(cmd), p.returncode, p.stderr.strip()))

    # Every figure, listed on stdout, a valid non-empty image.
    out = os.path.join(work, "figures")
    cmd = [sys.executable, script, run, "--out", out, "--dpi", "60", "--gif-frames", "6", "--gif-dpi", "50"]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True)
    if p.returncode != 0:
        fail("%s exited with %d: %s" % (" ".join(cmd), p.returncode, p.stderr.strip()))
    listed = p.stdout.split()
    expected = [os.path.join(out, f) for f in FIGURES]
    if sorted(listed) != sorted(expected):
        fail("the script printed %s, expected %s" % (listed, expected))
    for path in expected:
        if not os.path.isfile(path) or os.path.getsize(path) == 0:
            fail("%s: missing or empty" % path)
        with Image.open(path) as im:
            im.verify()
        with Image.open(path) as im:
            fmt = "GIF" if path.endswith(".gif") else "PNG"
            if im.format != fmt:
                fail("%s: a %s file, expected %s" % (path, im.format, fmt))
            if im.width < 100 or im.height < 100:
                fail("%s: %dx%d pixels" % (path, im.width, im.height))
            if fmt == "GIF" and getattr(im, "n_frames", 1) < 2:
                fail("%s: %d frame(s), expected an animation" % (path, im.n_frames))
            im.seek(0)
            extrema = im.convert("L").getextrema()
            if extrema[0] == extrema[1]:
                fail("%s: a blank image" % path)
        print("ok %s (%d bytes)" % (path, os.path.getsize(path)))

    # A missing or malformed input is refused with one line naming it.
    def refused(name, prepare):
        broken = os.path.join(work, "broken_" + name.replace("/", "_"))
        shutil.copytree(run, broken)
        prepare(os.path.join(broken, name))
        cmd = [sys.executable, script, broken, "--out", os.path.join(broken, "figures"), "--dpi", "40",
               "--gif-frames", "2", "--gif-dpi", "30"]
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True)
        lines = p.stderr.strip().splitlines()
        if p.returncode != 1 or len(lines) != 1 or os.path.join(broken, name) not in lines[0]:
            fail("with %s broken: exit %d, stderr %r; expected exit 1 and one line naming the file" %
                 (name, p.returncode, p.stderr))
        print("ok refused: %s" % lines[0])
        shutil.rmtree(broken)

    def truncate_weights(path):
        with open(path, "w") as f:
            f.write("t,alpha\n0,0.5\n")

    def corrupt_model(path):
        with open(path) as f:
            text = f.read()
        with open(path, "w") as f:
            f.write(text.replace("prior", "prior x", 1))

    def corrupt_cycles(path):
        with open(path) as f:
            lines = f.readlines()
        with open(path, "w") as f:
            f.write(lines[0])
            for line in lines[1:]:
                fields = line.split(",")
                fields[4] = "not-a-number"
                f.write(",".join(fields))

    refused("weights.csv", truncate_weights)
    refused("pick_and_pour.model", os.remove)
    refused("pick_and_pour.model", corrupt_model)
    refused("cycles.csv", corrupt_cycles)
    refused("demos/frames.csv", os.remove)
    shutil.rmtree(work)
    return 0


if __name__ == "__main__":
    sys.exit(main())
