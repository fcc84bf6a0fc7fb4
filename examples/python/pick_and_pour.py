#!/usr/bin/env python3
"""The pick-and-pour pipeline from Python: learn from the demonstrations that the C++ example writes, reproduce
the task for new frames, run the reactive controller in a closed loop with an obstacle, and plot.

    rlfd_pick_and_pour --scenario generalisation --trials 1 --cycles none --out RUN    # the demonstrations
    PYTHONPATH=build/.../python python3 examples/python/pick_and_pour.py RUN [--out FIGURE.png]

Reads RUN/demos/demo_NN.csv (t, x, y, z, qw, qx, qy, qz of the TCP), RUN/demos/joints_01.csv (the arm's start)
and RUN/demos/frames.csv (per demonstration the base, can and bucket frames as poses), learns as the C++
pipeline does (DTW with learned weights, then a TP-GMM on every second aligned sample with K by BIC) and
compares the result with RUN/pick_and_pour.model.
"""

import argparse
import glob
import os
import sys

import numpy as np

import rlfd


def read_csv(path):
    return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def pose_frames(rows):
    """TaskFrame of each pose row [x, y, z, qw, qx, qy, qz] (frame 1 base, 2 can, 3 bucket)."""
    return [rlfd.TaskFrame.from_pose(r[0:3], r[3:7]) for r in rows]


def unit_continuous_quaternions(x):
    """Rows [t, x, y, z, qw, qx, qy, qz] with unit quaternions, each on the hemisphere of the previous one
    (as the library's Demonstration with the pose layout prepares samples)."""
    x = x.copy()
    q = x[:, 4:8]
    q /= np.sqrt((q * q).sum(axis=1))[:, None]
    for n in range(1, len(q)):
        if q[n] @ q[n - 1] < 0:
            q[n] = -q[n]
    return x


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", help="the --out folder of rlfd_pick_and_pour")
    ap.add_argument("--out", default="pick_and_pour_python.png", help="the figure to write")
    ap.add_argument("--dt", type=float, default=0.01, help="control period of the closed loop [s]")
    args = ap.parse_args()

    # ---------------------------------------------------------------- learn
    demos = [np.ascontiguousarray(read_csv(p)) for p in sorted(glob.glob(os.path.join(args.run, "demos", "demo_*.csv")))]
    if not demos:
        sys.exit("no demonstrations in %s/demos" % args.run)
    frames_rows = read_csv(os.path.join(args.run, "demos", "frames.csv"))
    frames = [pose_frames(frames_rows[frames_rows[:, 0] == m + 1][:, 2:9]) for m in range(len(demos))]

    dtw = rlfd.learn_dtw_weights(demos, n_components=5, max_iterations=10)
    aligned = [unit_continuous_quaternions(a[::2]) for a in dtw.aligned]
    selection = rlfd.select_tpgmm_components(rlfd.frame_data(aligned, frames), 4, 20, init="time_bins",
                                             regularization=1e-6, init_regularization=1e-6)
    model = selection.best.model
    print("demonstrations %d, DTW reference %d (%s after %d rounds), mean alpha %.3f"
          % (len(demos), dtw.reference + 1, dtw.status, dtw.iterations, dtw.alpha.mean()))
    print("TP-GMM: K = %d by BIC over 4..20, EM %s in %d iterations"
          % (model.n_components, selection.best.status, selection.best.iterations))
    cpp_path = os.path.join(args.run, "pick_and_pour.model")
    if os.path.exists(cpp_path):
        cpp = rlfd.load_model(cpp_path)
        if cpp.n_components == model.n_components:
            print("the C++ pipeline's model (%s): K = %d, means within %.1e, covariances within %.1e"
                  % (cpp_path, cpp.n_components, np.abs(cpp.means - model.means).max(),
                     np.abs(cpp.covariances - model.covariances).max()))
        else:
            print("the C++ pipeline's model (%s): K = %d" % (cpp_path, cpp.n_components))
    duration = float(demos[dtw.reference][-1, 0])

    # ---------------------------------------------------------------- reproduce for new frames
    new = frames_rows[frames_rows[:, 0] == 1][:, 2:9].copy()
    new[1, 0:2] += [0.03, -0.02]   # the can 3.6 cm away from demonstration 1's
    new[2, 0:2] += [-0.02, 0.03]   # and the bucket
    new_frames = pose_frames(new)
    tp = rlfd.TpGmr(model, [0], list(range(1, 8)), new_frames, quaternion_output=3)
    times = np.linspace(0.0, duration, 500)
    mean, cov = tp.predict(times)

    # ---------------------------------------------------------------- closed loop with an obstacle
    q0 = read_csv(os.path.join(args.run, "demos", "joints_01.csv"))[0, 1:8]
    t_cross = 0.6 * duration
    x_cross = mean[np.searchsorted(times, t_cross), 0:3]
    waypoints = np.array([[t_cross - 1.0, 0, *(x_cross + [0.0, 0.6, 0.05]), 0.05],
                          [t_cross + 1.0, 0, *(x_cross + [0.0, -0.6, 0.05]), 0.05]])
    runs = {}
    for policy in ("paper", "no-avoidance"):
        runs[policy] = rlfd.simulate(model, new_frames, q0, dt=args.dt, duration=duration, obstacles=waypoints,
                                     policy=policy, on_contact="evade", recovery_time=0.02)
        s = runs[policy].summary
        print("%-13s cycles %d, min clearance %.3f m, collisions %d, cycles task/null-space/variant/stop %d/%d/%d/%d, "
              "median step %.1f us" % (policy, s["cycles"], s["min_clearance"], s["collisions"], s["cycles_task"],
                                       s["cycles_null_space"], s["cycles_variant"], s["cycles_stop"],
                                       s["step_time_median_us"]))

    # ---------------------------------------------------------------- plot
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    for d, a in zip(demos, dtw.aligned):
        ax[0].plot(d[:, 0], d[:, 3], color="0.75", lw=0.8)
        ax[0].plot(a[:, 0], a[:, 3], color="tab:blue", lw=0.8)
    ax[0].set(title="height: demonstrations (grey), aligned by DTW (blue)", xlabel="t [s]", ylabel="z [m]")
    sim = runs["paper"]
    for i, name in enumerate("xyz"):
        sd = 2 * np.sqrt(cov[:, i, i])
        ax[1].fill_between(times, mean[:, i] - sd, mean[:, i] + sd, alpha=0.25, color="C%d" % i)
        ax[1].plot(times, mean[:, i], color="C%d" % i, lw=1, label="GMR %s" % name)
        ax[1].plot(sim.t, sim.tool_position[:, i], color="C%d" % i, lw=1, ls="--")
    ax[1].set(title="new frames: GMR ± 2σ, arm (dashed)", xlabel="t [s]", ylabel="[m]")
    ax[1].legend(fontsize=8)
    for policy, style in (("paper", "-"), ("no-avoidance", ":")):
        ax[2].plot(runs[policy].t, runs[policy].clearance, ls=style, color="tab:red", label="clearance, " + policy)
    ax[2].plot(sim.t, np.minimum(sim.esf_min, 1.0), color="tab:purple", lw=0.8, label="ESF_min, paper")
    ax[2].plot(sim.t, 0.5 * sim.k, color="tab:green", lw=0.8, label="k / 2, paper")
    ax[2].axhline(0, color="k", lw=0.5)
    ax[2].set(title="an obstacle crosses the path", xlabel="t [s]", ylim=(-0.1, 0.6))
    ax[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print("figure %s" % args.out)


if __name__ == "__main__":
    main()
