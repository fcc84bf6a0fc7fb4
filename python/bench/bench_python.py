#!/usr/bin/env python3
"""Benchmarks of the Python bindings, in one process: fit_gmm against scikit-learn's GaussianMixture
(K = 10, 2400 x 8), and the cost of one ReactiveController.step called from Python.

    PYTHONPATH=build/.../python python3 python/bench/bench_python.py [--repeats 7]

fit_gmm is timed two ways, medians over the repeats: EM alone from the same start (both run exactly
--iterations E- and M-steps from the same priors, means and covariances; the average log-likelihoods are
printed to show it is the same computation), and each library's fit with its own defaults (k-means++ and
3 restarts for rlfd; sklearn's k-means, tol 1e-3). The step is timed per call over batches of calls with
3 obstacles, next to the C++ step() alone (the Simulation's step_time_us of the same cycles).
"""

import argparse
import os
import platform
import time
import warnings

import numpy as np

import rlfd


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def mixture_data(n=2400, d=8, k=10, seed=0):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-5, 5, (k, d))
    x = np.vstack([rng.normal(c, rng.uniform(0.3, 1.0, d), size=(n // k, d)) for c in centres])
    return np.ascontiguousarray(x[rng.permutation(len(x))])


def bench_fit(repeats, iterations):
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.mixture import GaussianMixture

    x = mixture_data()
    k = 10
    rng = np.random.default_rng(1)
    means = x[rng.choice(len(x), k, replace=False)]
    covs = np.array([np.cov(x.T)] * k)
    priors = np.full(k, 1.0 / k)
    start = rlfd.GaussianMixture(priors, means, covs)

    def ours():
        return rlfd.fit_gmm(x, init=start, tolerance=0.0, min_iterations=iterations, max_iterations=iterations)

    def theirs():
        g = GaussianMixture(k, covariance_type="full", reg_covar=1e-6, max_iter=iterations, tol=0.0,
                            weights_init=priors, means_init=means, precisions_init=np.linalg.inv(covs),
                            init_params="random")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            g.fit(x)
        return g

    ll_ours, ll_theirs = ours().avg_log_likelihood, theirs().score(x)
    t_ours, t_theirs = median_time(ours, repeats), median_time(theirs, repeats)
    print("fit_gmm, EM alone: K=10, 2400x8, %d iterations from the same start (avg LL %.10f vs %.10f)"
          % (iterations, ll_ours, ll_theirs))
    print("  rlfd.fit_gmm     %8.2f ms" % (1e3 * t_ours))
    print("  sklearn          %8.2f ms   (%.1fx)" % (1e3 * t_theirs, t_theirs / t_ours))

    def ours_default():
        return rlfd.fit_gmm(x, k, seed=1)

    def theirs_default():
        return GaussianMixture(k, covariance_type="full", random_state=1).fit(x)

    fo, ft = ours_default(), theirs_default()
    t_ours, t_theirs = median_time(ours_default, repeats), median_time(theirs_default, repeats)
    print("fit_gmm, each with its defaults and initialisation: rlfd %d iterations (avg LL %.4f), sklearn %d (%.4f)"
          % (fo.iterations, fo.avg_log_likelihood, ft.n_iter_, ft.score(x)))
    print("  rlfd.fit_gmm     %8.2f ms" % (1e3 * t_ours))
    print("  sklearn          %8.2f ms   (%.1fx)" % (1e3 * t_theirs, t_theirs / t_ours))


def bench_step(repeats, calls):
    # A TP-GMM of TCP poses along a joint path of the left arm, frames: the base and an object.
    arm = rlfd.YumiArm()
    q0 = np.array([-1.2933, -2.248, 1.412, 0.4712, -1.4556, 0.8622, -0.4067])
    q1 = q0 + np.array([0.4, 0.3, -0.2, 0.3, 0.2, -0.3, 0.2])
    rng = np.random.default_rng(0)
    frames = [rlfd.TaskFrame(np.eye(8), np.zeros(8)), rlfd.TaskFrame.from_pose([0.4, 0.1, 0.2], [0.9, 0, 0, 0.43589])]
    demos = []
    for _ in range(4):
        t = np.linspace(0, 1, 100)
        s = 3 * t ** 2 - 2 * t ** 3
        demos.append(np.array([[ti, *arm.fk(q0 + si * (q1 - q0) + rng.normal(0, 0.002, 7)).position,
                                *arm.fk(q0 + si * (q1 - q0)).quaternion] for ti, si in zip(t, s)]))
    model = rlfd.fit_tpgmm(rlfd.frame_data(demos, [frames] * 4), 10, init="time_bins").model
    obstacles = np.array([[1.0, 1.0, 1.0, 0.05, 0, 0, 0], [1.5, 0.2, 0.3, 0.05, 0, 0, 0], [0.2, 1.5, 0.3, 0.1, 0, 0, 0]])
    controller = rlfd.ReactiveController(model, frames)
    dt = 0.001
    per_call = []
    for _ in range(repeats):
        controller.reset()
        q = q0.copy()
        start = time.perf_counter()
        for n in range(calls):
            cmd = controller.step(n * dt, q, obstacles, dt)
        per_call.append((time.perf_counter() - start) / calls)
    sim = rlfd.simulate(model, frames, q0, dt=dt, cycles=calls, obstacles=np.repeat(obstacles[None], calls, axis=0))
    print("ReactiveController.step from Python (K=10, P=2, 3 obstacles), median of %d x %d calls" % (repeats, calls))
    print("  step() through Python  %8.2f us per call (mode of the last: %s)" % (1e6 * float(np.median(per_call)), cmd.mode))
    print("  the C++ step() alone   %8.2f us (median of the same cycles in rlfd.simulate)"
          % float(np.median(sim.step_time_us)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--iterations", type=int, default=50)
    ap.add_argument("--calls", type=int, default=20000)
    args = ap.parse_args()
    print("machine: %s, %d CPUs, Python %s, NumPy %s" % (platform.processor() or platform.machine(), os.cpu_count(),
                                                         platform.python_version(), np.__version__))
    try:
        import sklearn
        print("scikit-learn %s" % sklearn.__version__)
        try:
            from threadpoolctl import threadpool_info
            for pool in threadpool_info():
                print("  %s %s: %s threads, %s" % (pool.get("internal_api"), pool.get("version"), pool.get("num_threads"),
                                                    pool.get("architecture")))
        except ImportError:
            pass
        bench_fit(args.repeats, args.iterations)
    except ImportError:
        print("scikit-learn is not installed: fit_gmm is not compared (Debian: python3-sklearn)")
    bench_step(args.repeats, args.calls)


if __name__ == "__main__":
    main()
