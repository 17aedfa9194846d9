"""Kinematic bodies driven from Python: the callback is what the body does, and its exceptions
come out of step()."""
import math

import numpy as np
import pytest

import sphfsi


def paddle(w):
    return w.add_body(name="paddle", shape="box", half_extents=(0.01, 0.015, 0.02), motion="kinematic",
                      position=(0.05, 0.015, 0.06))


def swing(t):
    # Up to 0.2 rad about y and 5 mm along x, 2 Hz, as the tuple form.
    w = 2 * math.pi * 2.0
    a, da = 0.2 * math.sin(w * t), 0.2 * w * math.cos(w * t)
    return ((0.05 + 0.005 * math.sin(w * t), 0.015, 0.06), (math.cos(a / 2), 0.0, math.sin(a / 2), 0.0),
            (0.005 * w * math.cos(w * t), 0.0, 0.0), (0.0, da, 0.0))


def test_a_callback_moves_the_body_as_prescribed(tank):
    w = tank()
    b = paddle(w)
    times = []

    def f(t):
        times.append(t)
        return swing(t)

    w.set_motion(b, f)
    for _ in range(40):
        w.step()
    assert times and times[-1] == pytest.approx(w.time, abs=1e-15)
    x, q, v, om = swing(w.time)
    s = w.body_state(b)
    assert np.allclose(s.position, x, rtol=0, atol=1e-12)
    q_sign = 1.0 if np.dot(s.orientation, q) > 0 else -1.0  # q and -q are one rotation
    assert np.allclose(s.orientation, q_sign * np.array(q), rtol=0, atol=1e-12)
    assert np.allclose(s.velocity, v, rtol=0, atol=1e-12)
    assert np.allclose(s.angular_velocity, om, rtol=0, atol=1e-12)
    assert np.linalg.norm(w.fluid_force(b)) > 0  # coupled: the fluid sees it


def test_a_callback_may_return_a_body_state(tank):
    w = tank()
    b = paddle(w)
    w.set_motion(b, sphfsi.KinematicMotion.callback(
        lambda t: sphfsi.BodyState(position=(0.05 + 0.1 * t, 0.015, 0.06), velocity=(0.1, 0, 0))))
    w.advance_to(0.005)
    assert w.body_state(b).position[0] == pytest.approx(0.05 + 0.1 * w.time, abs=1e-12)


def test_built_in_motions(tank):
    w = tank()
    b = paddle(w)
    w.set_motion("paddle", sphfsi.KinematicMotion.linear((0.1, 0, 0)))
    w.advance_to(0.005)
    assert w.body_state(b).position[0] == pytest.approx(0.05 + 0.1 * w.time, abs=1e-12)
    assert repr(sphfsi.KinematicMotion.linear((0.1, 0, 0))) == "KinematicMotion.linear([0.1, 0.0, 0.0])"


class Boom(Exception):
    pass


def test_an_exception_in_a_callback_comes_out_of_step(tank):
    w = tank()
    b = paddle(w)

    def f(t):
        if t > 0.002:
            raise Boom(f"no motion at t = {t:.4f}")
        return swing(t)

    w.set_motion(b, f)
    with pytest.raises(Boom, match="no motion at t = 0.00"):
        for _ in range(1000):
            w.step()
    assert w.time < 0.003


def test_bad_callbacks_are_input_errors(tank):
    w = tank()
    b = paddle(w)
    with pytest.raises(sphfsi.InputError, match="needs a callable"):
        sphfsi.KinematicMotion.callback(3)
    w.set_motion(b, lambda t: 3)
    with pytest.raises(sphfsi.InputError, match="must return a BodyState or"):
        w.step()
    w2 = tank()
    b2 = paddle(w2)
    w2.set_motion(b2, lambda t: ((0.05, 0.015, 0.06), (2, 0, 0, 0), (0, 0, 0), (0, 0, 0)))
    with pytest.raises(sphfsi.InputError, match="unit quaternion"):
        w2.step()
    w3 = tank()
    d = w3.add_body(half_extents=(0.01, 0.015, 0.01), density=500, position=(0.05, 0.015, 0.09))
    with pytest.raises(sphfsi.InputError, match="not kinematic"):
        w3.set_motion(d, swing)
