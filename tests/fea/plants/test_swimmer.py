import numpy as np
import pytest

from fea.core import se2
from fea.core.errors import SettingsError
from fea.plants.swimmer import (LINK, SwimmerSettings, joint_trajectory, link_frames, link_velocity_maps,
                         local_connection, simulate_swimmer)


def test_connection_at_straight_shape():
    expected = np.array([[0, 0], [1 / 18, 1 / 18], [-7 / 27, 7 / 27]])
    np.testing.assert_allclose(local_connection(np.zeros(2)), expected, atol=1e-14)


def test_link_velocity_maps_by_finite_differences():
    rng = np.random.default_rng(3)
    r = rng.uniform(-1, 1, size=2)
    h = 1e-7
    left0, right0 = link_frames(r)
    J_left, J_right = link_velocity_maps()
    left1, _ = link_frames(r + [h, 0])
    _, right1 = link_frames(r + [0, h])
    np.testing.assert_allclose(se2.relative(left0, left1)[0] / h, J_left, atol=1e-6)
    np.testing.assert_allclose(se2.relative(right0, right1)[0] / h, J_right, atol=1e-6)


def test_connection_mirror_symmetry():
    # Reflecting front-back swaps the joints, keeps v_y and flips v_x and omega.
    rng = np.random.default_rng(4)
    r = rng.uniform(-1, 1, size=(5, 2))
    A = local_connection(r)
    A_swapped = local_connection(r[:, ::-1])
    np.testing.assert_allclose(A_swapped[:, 0, ::-1], -A[:, 0], atol=1e-12)
    np.testing.assert_allclose(A_swapped[:, 1, ::-1], A[:, 1], atol=1e-12)
    np.testing.assert_allclose(A_swapped[:, 2, ::-1], -A[:, 2], atol=1e-12)


def test_isotropic_drag_keeps_centroid_fixed(perturbed_schedule):
    # With equal drag coefficients the drag force is proportional to each link's centre velocity,
    # so the centroid of the three link centres cannot move.
    settings = SwimmerSettings(drag_ratio=1.0, substeps=8)
    rec = simulate_swimmer(perturbed_schedule, settings)
    left, right = link_frames(rec.shape)
    centroid_body = (left[:, :2] + right[:, :2]) / 3.0
    R = se2.rotation(rec.pose[:, 2])
    centroid = rec.pose[:, :2] + (R @ centroid_body[:, :, None])[..., 0]
    assert np.ptp(rec.pose[:, 0]) > 1e-3  # the body frame itself does move
    np.testing.assert_allclose(centroid - centroid[0], 0.0, atol=1e-8)


def test_joint_trajectory_solves_the_ode(swimmer_settings, perturbed_schedule):
    t = np.linspace(perturbed_schedule.time_s[0] + 10, perturbed_schedule.time_s[-1] - 10, 4001)
    r, r_dot = joint_trajectory(perturbed_schedule, swimmer_settings, t)
    c = np.asarray(swimmer_settings.joint_rate_per_h) / 3600
    r_ss = np.asarray(swimmer_settings.gain_rad_per_C) * (perturbed_schedule.temperature_at(t)[:, None] - swimmer_settings.reference_C)
    np.testing.assert_allclose(r_dot, c * (r_ss - r), atol=1e-15)
    h = 0.5
    r_plus, _ = joint_trajectory(perturbed_schedule, swimmer_settings, t + h)
    r_minus, _ = joint_trajectory(perturbed_schedule, swimmer_settings, t - h)
    np.testing.assert_allclose((r_plus - r_minus) / (2 * h), r_dot, atol=1e-6 * np.abs(r_dot).max())
    r0, _ = joint_trajectory(perturbed_schedule, swimmer_settings, perturbed_schedule.time_s[:1])
    np.testing.assert_allclose(r0[0], np.asarray(swimmer_settings.gain_rad_per_C) * (50.0 - swimmer_settings.reference_C))


def test_pose_converges_at_fourth_order(perturbed_schedule):
    ref = simulate_swimmer(perturbed_schedule, SwimmerSettings(substeps=64)).pose[-1]
    errors = [np.abs(simulate_swimmer(perturbed_schedule, SwimmerSettings(substeps=n)).pose[-1] - ref).max()
              for n in (1, 2, 4)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[0] > 1e-10, "the coarse run should show some integration error"
    assert np.all(orders > 3.5), orders


def test_nominal_cycle_moves_forward_every_cycle(swimmer_settings, nominal_schedule):
    rec = simulate_swimmer(nominal_schedule, swimmer_settings)
    starts = np.append(nominal_schedule.cycle_start_s, nominal_schedule.time_s[-1])
    idx = np.searchsorted(rec.time_s, starts)
    np.testing.assert_allclose(rec.time_s[idx], starts)
    dx = se2.relative(rec.pose[idx[:-1]], rec.pose[idx[1:]])[:, 0]
    assert np.all(dx > 0), dx  # same sign in every cycle, warm-up included
    assert np.all(dx[1:] > 0.001), dx
    assert abs(dx[-1] - dx[-2]) < 1e-3 * dx[-1]  # periodic orbit reached


@pytest.mark.parametrize(
    "mapping, message",
    [
        ({"drag_ratio": 0.5}, r"'drag_ratio' = 0.5 is out of range; expected a value in \[1.0, 1000.0\]"),
        ({"joint_rate_per_h": [1.0, 0.0]}, r"'joint_rate_per_h\[1\]' = 0.0 is out of range"),
        ({"joint_rate_per_h": [1.0]}, "must be a list of 2 numbers"),
        ({"substeps": 1.5}, "'substeps' must be an integer, got 1.5"),
        ({"drag": 2}, r"unknown swimmer setting\(s\) \['drag'\]"),
        ({"reference_C": "hot"}, "'reference_C' must be a number, got 'hot'"),
    ],
)
def test_bad_settings_are_named(mapping, message):
    with pytest.raises(SettingsError, match=message):
        SwimmerSettings.from_mapping(mapping)


def test_link_length():
    assert LINK == pytest.approx(1 / 3)
