import numpy as np

from fea.core import se2


def test_inverse_and_compose():
    rng = np.random.default_rng(0)
    g = rng.normal(size=(20, 3))
    np.testing.assert_allclose(se2.compose(g, se2.inverse(g)), 0.0, atol=1e-12)
    a, b, c = rng.normal(size=(3, 20, 3))
    np.testing.assert_allclose(se2.compose(se2.compose(a, b), c), se2.compose(a, se2.compose(b, c)), atol=1e-12)


def test_adjoint_maps_twists_between_frames():
    # A frame B rotating at unit rate about its own origin, placed at (1, 0) in A, moves A-origin-fixed
    # points... check Ad_g against the derivative of g exp(t xi) g^{-1} at t = 0 by finite differences.
    rng = np.random.default_rng(1)
    g = rng.normal(size=3)
    xi = rng.normal(size=3)
    h = 1e-6
    step = se2.compose(se2.compose(g, h * xi), se2.inverse(g))  # first order in h
    np.testing.assert_allclose(step / h, se2.adjoint(g) @ xi, rtol=1e-5, atol=1e-5)


def test_accumulate_matches_sequential_compose():
    rng = np.random.default_rng(2)
    inc = rng.normal(scale=0.3, size=(50, 3))
    start = np.array([1.0, -2.0, 0.4])
    out = se2.accumulate(start, inc)
    g = start
    for k in range(50):
        g = se2.compose(g, inc[k])
        np.testing.assert_allclose(out[k + 1], g, atol=1e-12)


def test_body_velocity_of_circular_motion():
    # Constant body twist (v, 0, w): a circle of radius v / w.
    v, w = 2.0, 0.5
    t = np.linspace(0, 10, 11)
    theta = w * t
    pose = np.column_stack([v / w * np.sin(theta), v / w * (1 - np.cos(theta)), theta])
    rate = np.column_stack([v * np.cos(theta), v * np.sin(theta), np.full_like(t, w)])
    np.testing.assert_allclose(se2.body_velocity(pose, rate), np.tile([v, 0, w], (11, 1)), atol=1e-12)
