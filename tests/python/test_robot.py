"""The YuMi arms and the ESF: FK and the tool Jacobian against the `rlfd` tool, capsules and their motion against
the C++ helper (bit for bit; the Jacobian and the capsule velocities up to how the compiler fused multiply-adds), the Jacobian against central differences of FK, link_esf against `rlfd esf` and a
dense sampling of the point field, point_esf against its formula, and bad input."""

import numpy as np
import pytest

import rlfd
from conftest import assert_rounding_close, floats

Q = np.array([0.1, -0.5, 0.2, 0.3, -0.4, 0.5, 0.6])


@pytest.mark.parametrize("side, geometry, tool", [("left", "urdf", "tcp"), ("right", "abb", "tcp"), ("left", "urdf", "tool0")])
def test_fk_and_jacobian_match_the_cli_bit_for_bit(cli, side, geometry, tool):
    out = cli("fk", "--arm", "yumi-" + side, "--geometry", geometry, "--frame", tool, "--jacobian", *[repr(v) for v in Q])
    arm = rlfd.YumiArm(side, geometry=geometry, tool=tool)
    k = arm.fk(Q)
    assert np.array_equal(k.position, floats(out["position"]))
    assert np.array_equal(k.quaternion, floats(out["quaternion"]))
    j = arm.tool_jacobian(Q)
    assert_rounding_close(j, np.array([floats(out["jacobian_row_%d" % (r + 1)]) for r in range(6)]))
    assert (out["within_limits"][0] == "yes") == arm.within_limits(Q)


def test_jacobian_is_the_derivative_of_fk():
    arm = rlfd.YumiArm()
    j = arm.tool_jacobian(Q)
    h = 1e-6
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = h
        p1, p0 = arm.fk(Q + dq), arm.fk(Q - dq)
        assert np.allclose(j[:3, i], (p1.position - p0.position) / (2 * h), atol=1e-8)
        dr = (p1.rotation - p0.rotation) / (2 * h) @ arm.fk(Q).rotation.T  # skew(omega)
        assert np.allclose(j[3:, i], [dr[2, 1], dr[0, 2], dr[1, 0]], atol=1e-8)
    k = arm.fk(Q)
    assert np.allclose(k.frame_positions[-1] + 0.1142 * k.frame_rotations[-1][:, 2], k.position, atol=1e-15)


def test_capsules_match_the_library_bit_for_bit(helper):
    qd = np.linspace(-1.0, 1.0, 7)
    for side in ("left", "right"):
        rows = np.array(helper("capsules", side, *[repr(v) for v in Q], *[repr(v) for v in qd]))
        arm = rlfd.YumiArm(side)
        assert np.array_equal(arm.capsules(Q), rows[:, :7])
        assert_rounding_close(arm.capsule_velocities(Q, qd), rows[:, 7:])
    assert rlfd.YumiArm().capsule_frames == [1, 2, 3, 4, 5, 6, 7, 7]


def test_link_esf_matches_the_cli_and_dense_sampling(cli):
    args = dict(a=[0, 0, 0], b=[1, 0, 0], radius=0.1, obstacle_center=[0.5, 0.4, 0], obstacle_radius=0.1,
                obstacle_velocity=[0, -1, 0], omega=[0, 0, 2])
    out = cli("esf", "--capsule", "0,0,0,1,0,0,0.1", "--omega", "0,0,2", "--obstacle", "0.5,0.4,0,0.1,0,-1,0")
    e = rlfd.link_esf(**args)
    assert e.esf == float(out["esf"][0]) and e.s == float(out["s"][0])
    assert np.array_equal(e.gradient, floats(out["gradient"])) and e.status == out["status"][0]
    # Dense sampling of the point field along the axis: the minimum is exact.
    s = np.linspace(0, 1, 200001)
    p = np.column_stack([s, 0 * s, 0 * s])
    v = np.cross([0, 0, 2], np.array([1.0, 0, 0]))[None, :] * s[:, None]
    r = p - np.array(args["obstacle_center"])
    rel = np.array(args["obstacle_velocity"]) - v
    field = np.linalg.norm(r, axis=1) - 0.2 - 0.03 * np.einsum("ij,ij->i", r, rel) / np.linalg.norm(r, axis=1)
    assert e.esf <= field.min() + 1e-12 and e.esf == pytest.approx(field.min(), abs=1e-9)
    still = rlfd.link_esf([0, 0, 0], [1, 0, 0], 0.1, [0.5, 0.4, 0], 0.1)
    assert still.distance == pytest.approx(0.2, abs=1e-15) and still.esf == pytest.approx(0.2, abs=1e-15)
    inside = rlfd.link_esf([0, 0, 0], [1, 0, 0], 0.1, [0.5, 0.05, 0], 0.1)
    assert inside.status == "penetration" and inside.distance < 0


def test_point_esf_is_its_formula():
    e = rlfd.point_esf([1.0, 0, 0], [0, 0.5, 0], 0.05, [0, 0, 0], 0.1, obstacle_velocity=[1.0, 0, 0], alpha=0.03)
    assert e.esf == pytest.approx(1.0 - 0.15 - 0.03 * 1.0, rel=1e-15)
    assert e.status == "ok"


def test_robot_bad_input_is_a_value_error():
    arm = rlfd.YumiArm()
    with pytest.raises(ValueError, match="YumiArm.fk: q must be a vector of 7"):
        arm.fk(np.zeros(6))
    with pytest.raises(ValueError, match="YumiArm.fk: q has a NaN"):
        arm.fk([0, 0, np.nan, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="YumiArm: arm"):
        rlfd.YumiArm("middle")
    with pytest.raises(ValueError, match="geometry"):
        rlfd.YumiArm("left", geometry="cad")
    with pytest.raises(ValueError, match="link_esf: radius"):
        rlfd.link_esf([0, 0, 0], [1, 0, 0], -0.1, [0, 1, 0], 0.1)
    with pytest.raises(ValueError, match="link_esf: obstacle_center"):
        rlfd.link_esf([0, 0, 0], [1, 0, 0], 0.1, [0, np.inf, 0], 0.1)
