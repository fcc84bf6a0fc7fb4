"""The reactive controller and the closed loop: simulate against `rlfd simulate` on the same model, frames and
obstacles (the same library calls: the rows agree to rounding, the discrete columns exactly), the controller's
step against its own simulation, the obstacle waypoints against the documented interpolation, and bad input."""

import threading
import time

import numpy as np
import pytest

import rlfd
from conftest import read_csv, write_csv

POSE = ["t", "x", "y", "z", "qw", "qx", "qy", "qz"]
Q0 = np.array([-1.2933, -2.248, 1.412, 0.4712, -1.4556, 0.8622, -0.4067])


def task_model(count=4, n=50, seed=0):
    """A TP-GMM of TCP poses along a joint path of the left arm (two frames: the base and a fixed object)."""
    rng = np.random.default_rng(seed)
    arm = rlfd.YumiArm()
    q1 = Q0 + np.array([0.4, 0.3, -0.2, 0.3, 0.2, -0.3, 0.2])
    frames = [rlfd.TaskFrame(np.eye(8), np.zeros(8)), rlfd.TaskFrame.from_pose([0.4, 0.1, 0.2], [0.9, 0.0, 0.0, 0.43589])]
    demos = []
    for _ in range(count):
        t = np.linspace(0, 1, n)
        s = 3 * t ** 2 - 2 * t ** 3
        rows = []
        for ti, si in zip(t, s):
            k = arm.fk(Q0 + si * (q1 - Q0) + rng.normal(0, 0.002, 7))
            rows.append([ti, *k.position, *k.quaternion])
        demos.append(np.array(rows))
    data = rlfd.frame_data(demos, [frames] * count)
    return rlfd.fit_tpgmm(data, 3, init="time_bins").model, frames


def write_model_and_frames(tmp_path, model, frames):
    rlfd.save_model(str(tmp_path / "task.model"), model, columns=POSE, input_range=[[0.0, 1.0]], frame_layout="pose")
    rows = []
    for p, f in enumerate(frames):
        # The frame's pose: b holds the position, and the first column of its quaternion block L(q) is q.
        rows.append([1, p + 1, *f.b[1:4], *f.A[4:8, 4]])
    write_csv(tmp_path / "frames.csv", ["demo", "frame", "x", "y", "z", "qw", "qx", "qy", "qz"], rows)


def obstacle_waypoints(cycles, dt):
    """A sphere sweeping through the gripper's path and one far away, with a waypoint at every cycle."""
    rows = []
    for n in range(cycles + 1):
        t = n * dt
        rows.append([t, 0, 0.55 - 0.5 * t, 0.35, 0.35, 0.05])
        rows.append([t, 1, 2.0, 2.0, 2.0 + 0.01 * t, 0.1])
    return np.array(rows)


def test_simulate_matches_rlfd_simulate(cli, tmp_path):
    model, frames = task_model()
    write_model_and_frames(tmp_path, model, frames)
    dt, cycles = 0.01, 120
    way = obstacle_waypoints(cycles, dt)
    write_csv(tmp_path / "obstacles.csv", ["t", "id", "x", "y", "z", "radius"], way)
    out = cli("simulate", tmp_path / "task.model", "--frames", tmp_path / "frames.csv", "--q0", ",".join(map(repr, Q0)),
              "--obstacles", tmp_path / "obstacles.csv", "--dt", dt, "--duration", 1.2, "--out", tmp_path / "cycles.csv")
    columns, rows = read_csv(tmp_path / "cycles.csv")
    col = {c: i for i, c in enumerate(columns)}
    loaded = rlfd.load_model(str(tmp_path / "task.model"))
    sim = rlfd.simulate(loaded, frames, Q0, dt=dt, duration=1.2, obstacles=way)
    assert sim.cycles == int(out["cycles"][0]) == 120
    assert np.array_equal(sim.t, rows[:, col["t"]])
    assert np.array_equal(sim.mode, rows[:, col["mode"]].astype(int))
    assert np.array_equal(sim.status, rows[:, col["status"]].astype(int))
    assert np.array_equal(sim.closest_capsule, rows[:, col["closest_capsule"]].astype(int))
    assert np.array_equal(sim.closest_obstacle, rows[:, col["closest_obstacle"]].astype(int))
    q = rows[:, [col["q%d" % i] for i in range(1, 8)]]
    assert np.allclose(sim.q, q, rtol=0, atol=1e-9)
    assert np.allclose(sim.tool_position, rows[:, [col["x"], col["y"], col["z"]]], rtol=0, atol=1e-9)
    assert np.allclose(sim.tool_orientation, rows[:, [col[c] for c in ("qw", "qx", "qy", "qz")]], rtol=0, atol=1e-9)
    assert np.allclose(sim.target_position, rows[:, [col["xn"], col["yn"], col["zn"]]], rtol=0, atol=1e-9)
    assert np.allclose(sim.k, rows[:, col["k"]], rtol=0, atol=1e-9)
    assert np.allclose(sim.esf_min, rows[:, col["esf_min"]], rtol=1e-9, atol=1e-9)
    assert np.allclose(sim.clearance, rows[:, col["clearance"]], rtol=0, atol=1e-9)
    summary = sim.summary
    for key in ("collisions", "cycles_task", "cycles_null_space", "cycles_variant", "cycles_stop", "failed_cycles"):
        assert summary[key] == int(out[key][0]), key
    assert summary["min_clearance"] == pytest.approx(float(out["min_clearance"][0]), abs=1e-9)
    assert summary["cycles_task"] < cycles  # the obstacle made the controller act


def test_step_reproduces_the_simulation():
    model, frames = task_model()
    dt = 0.01
    states = rlfd.obstacles_from_waypoints(obstacle_waypoints(60, dt), np.arange(60) * dt)
    sim = rlfd.simulate(model, frames, Q0, dt=dt, cycles=60, obstacles=states)
    c = rlfd.ReactiveController(model, frames, obstacle_capacity=2)
    q = Q0.copy()
    for n in range(60):
        cmd = c.step(n * dt, q, states[n], dt)
        assert cmd.mode_index == sim.mode[n] and cmd.status == "ok"
        # q + qdot dt in NumPy rounds once more than the C++ loop's fused multiply-add may.
        assert np.allclose(cmd.qdot, sim.qdot[n], rtol=0, atol=1e-9)
        assert np.allclose(cmd.tool_position, sim.tool_position[n], rtol=0, atol=1e-12)
        q = q + cmd.qdot * dt
    assert c.settings["policy"] == "paper" and c.n_frames == 2
    baseline = rlfd.simulate(model, frames, Q0, dt=dt, cycles=60, obstacles=states, policy="no-avoidance")
    assert set(baseline.mode) <= {0, 1, 2, 3} and baseline.summary["controller"] == "no-avoidance"
    assert rlfd.ReactiveController(model, frames, arm="right").arm == "right"


def test_obstacle_waypoints_are_interpolated_as_documented():
    way = np.array([[0.0, 3, 0, 0, 0, 0.1], [1.0, 3, 1, 2, 3, 0.3], [0.5, 1, 5, 5, 5, 0.2]])
    s = rlfd.obstacles_from_waypoints(way, [-1.0, 0.25, 1.0, 2.0])
    assert s.shape == (4, 2, 7)
    assert np.array_equal(s[:, 0, :3], np.full((4, 3), 5.0)) and np.all(s[:, 0, 4:] == 0)  # id 1: one row, held
    assert np.allclose(s[1, 1], [0.25, 0.5, 0.75, 0.15, 1, 2, 3])
    assert np.allclose(s[0, 1], [0, 0, 0, 0.1, 0, 0, 0]) and np.allclose(s[2, 1], [1, 2, 3, 0.3, 0, 0, 0])
    assert rlfd.cycle_count(1.2, 0.01) == 120 and rlfd.cycle_count(1.2049, 0.01) == 120


def test_the_simulation_releases_the_gil():
    model, frames = task_model()
    span = {}

    def run():
        span["start"] = time.perf_counter()
        span["sim"] = rlfd.simulate(model, frames, Q0, dt=0.001, cycles=60000)
        span["end"] = time.perf_counter()

    worker = threading.Thread(target=run)
    ticks = []
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0)
    worker.join()
    assert span["sim"].cycles == 60000
    assert len([t for t in ticks if span["start"] < t < span["end"]]) > 10


def test_controller_bad_input_is_a_value_error():
    model, frames = task_model(2, 20)
    c = rlfd.ReactiveController(model, frames)
    with pytest.raises(ValueError, match="ReactiveController.step: q has a NaN"):
        c.step(0.0, [0, 0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ValueError, match="ReactiveController.step: t must be a finite"):
        c.step(np.inf, Q0)
    with pytest.raises(ValueError, match="dt must be > 0"):
        c.step(0.0, Q0, dt=0.0)
    with pytest.raises(ValueError, match="obstacles must have shape"):
        c.step(0.0, Q0, np.zeros((2, 5)))
    with pytest.raises(ValueError, match="negative radius"):
        c.step(0.0, Q0, [[0, 0, 0, -1.0]])
    with pytest.raises(ValueError, match="obstacle_capacity"):
        c.step(0.0, Q0, np.zeros((17, 4)))
    with pytest.raises(ValueError, match="rho1"):
        rlfd.ReactiveController(model, frames, rho1=-1.0)
    with pytest.raises(ValueError, match="policy"):
        rlfd.ReactiveController(model, frames, policy="fast")
    with pytest.raises(TypeError, match="unknown setting 'speed'"):
        rlfd.ReactiveController(model, frames, speed=2.0)
    with pytest.raises(ValueError, match="model must be an 8-D"):
        rlfd.ReactiveController(rlfd.fit_tpgmm([np.random.default_rng(0).normal(size=(50, 3))], 2).model)
    with pytest.raises(ValueError, match="frames has 1 frames"):
        c.update_frames(frames[:1])
    with pytest.raises(ValueError, match="simulate: q0 q1"):
        rlfd.simulate(model, frames, np.full(7, 3.5), dt=0.01, cycles=5)
    with pytest.raises(ValueError, match="exactly one of duration and cycles"):
        rlfd.simulate(model, frames, Q0, dt=0.01)
    assert c.attach_capsule([0, 0, 0], [0, 0, 0.1], 0.03) == 0 and c.n_attached == 1
    assert c.step(0.0, Q0).status == "ok"


def test_controller_acceleration_bound_limits_the_change_of_qdot():
    # From rest towards a target away from Q0: without the bound the first command is a velocity step;
    # with it no joint's q̇ changes by more than a·dt per cycle, and the settings read back.
    model, frames = task_model(2, 20)
    free = rlfd.ReactiveController(model, frames)
    assert np.isinf(free.settings["joint_acceleration_limit"]) and np.isinf(free.settings["max_correction_speed"])
    a, dt = 5.0, 0.001
    c = rlfd.ReactiveController(model, frames, joint_acceleration_limit=a, max_correction_speed=0.2)
    assert c.settings["joint_acceleration_limit"] == a and c.settings["max_correction_speed"] == 0.2
    q, last = np.array(Q0, dtype=float), np.zeros(7)
    first = free.step(0.0, q, dt=dt).qdot
    assert np.abs(first).max() > 10 * a * dt
    for _ in range(200):
        cmd = c.step(0.0, q, dt=dt)
        assert np.abs(cmd.qdot - last).max() <= a * dt * (1 + 1e-12)
        last = cmd.qdot
        q = q + cmd.qdot * dt
    assert cmd.acceleration_scale <= 1.0
    with pytest.raises(ValueError, match="joint_acceleration_limit"):
        rlfd.ReactiveController(model, frames, joint_acceleration_limit=0.0)
    with pytest.raises(ValueError, match="max_correction_rate"):
        rlfd.ReactiveController(model, frames, max_correction_rate=float("nan"))


def test_controller_time_rate_scales_the_feed_forward():
    # With the task alone (no obstacles, no limit active) q̇ = J† (K e + r ẋ_n) is affine in the rate r.
    model, frames = task_model(2, 20)
    c = rlfd.ReactiveController(model, frames)
    assert c.time_rate == 1.0
    qdot = {}
    for r in (0.0, 0.5, 1.0):
        c.reset()
        c.set_time_rate(r)
        cmd = c.step(0.3, Q0)
        assert cmd.status == "ok" and cmd.mode == "task"
        qdot[r] = np.array(cmd.qdot)
    assert np.linalg.norm(qdot[1.0] - qdot[0.0]) > 1e-6
    assert np.allclose(qdot[0.5], 0.5 * (qdot[0.0] + qdot[1.0]), rtol=0, atol=1e-12)
    for bad in (-0.1, np.nan, np.inf):
        with pytest.raises(ValueError, match="set_time_rate: rate"):
            c.set_time_rate(bad)
    assert c.time_rate == 1.0
