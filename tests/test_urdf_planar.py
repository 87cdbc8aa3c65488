"""A planar mechanism written as URDF (three revolute joints about z, tests/planar_urdf.py) gives
the planar model's numbers: the seed's arms as URDF files, with the seed's experiment, reproduce
the seed's Model outputs to 1e-12 and its closed loop to 1e-12 rad (the same kernels, the
parameters to round-off); a URDF arm that is not planar is refused naming the joint."""
import tomllib

import numpy as np
import pytest

import pycoop
from planar_urdf import SEED, seed_links, write_planar_arm_urdf
from pycoop.errors import ScenarioError


def _seed_as_urdf(tmp_path, edit=None):
    """The seed scenario with each arm's [[arms.links]] replaced by a URDF file."""
    raw = SEED.read_text()
    data = tomllib.loads(raw)
    head, _, rest = raw.partition("[[arms]]")
    arms_text = []
    for i, arm in enumerate(data["arms"]):
        links, _ = seed_links(i)
        urdf = tmp_path / f"arm{i}.urdf"
        write_planar_arm_urdf(urdf, links) if edit is None else urdf.write_text(edit(i, links))
        vec = lambda v: "[" + ", ".join(repr(float(x)) for x in v) + "]"
        arms_text.append(f'[[arms]]\nurdf = "{urdf.name}"\nbase = {vec(arm["base"])}\ngrasp = {vec(arm["grasp"])}\n'
                         f'elbow = {arm.get("elbow", 1)}\n')
    # everything after the arms (object and the experiment) as the seed has it
    tail = rest[rest.index("[object]"):]
    path = tmp_path / "seed_urdf.toml"
    path.write_text(head + "\n".join(arms_text) + "\n" + tail)
    return path


def test_seed_as_urdf_gives_the_seed_model_and_loop(tmp_path):
    path = _seed_as_urdf(tmp_path)
    seed, mine = pycoop.load_scenario("seed"), pycoop.load_scenario(path)
    assert mine.kind == "planar"
    for a, b in zip(seed.arms, mine.arms):
        assert a.base == b.base and a.grasp == b.grasp
        for la, lb in zip(a.links, b.links):
            # the URDF stores the inertia about the link origin (and yourdfpy m·c/m): back at the
            # COM to round-off
            assert (la.length, la.mass) == (lb.length, lb.mass)
            assert lb.com == pytest.approx(la.com, rel=1e-12)
            assert lb.inertia == pytest.approx(la.inertia, rel=1e-12, abs=1e-15)
    ma, mb = pycoop.Model(seed), pycoop.Model(mine)
    assert np.max(np.abs(ma.theta() - mb.theta()) / np.maximum(np.abs(ma.theta()), 1e-300)) <= 1e-12
    np.testing.assert_allclose(mb.kin, ma.kin, rtol=1e-12, atol=1e-15)
    q = ma.desired([0.0, 0.5, 0.1], np.zeros(3), np.zeros(3))[0]
    ta, tb = ma.terms(q, np.full(3, 0.2)), mb.terms(q, np.full(3, 0.2))
    for key in ta:
        np.testing.assert_allclose(tb[key], ta[key], rtol=1e-12, atol=1e-14, err_msg=key)
    ra, rb = pycoop.simulate(seed, duration=1.0), pycoop.simulate(mine, duration=1.0)
    np.testing.assert_allclose(rb.q, ra.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(rb.f, ra.f, rtol=0, atol=1e-9)


def test_a_urdf_arm_that_is_not_planar_is_refused(tmp_path):
    def tilt(i, links):
        from planar_urdf import planar_arm_urdf
        text = planar_arm_urdf(links)
        return text.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 1 0"/>', 1) if i == 1 else text
    with pytest.raises(ScenarioError, match=r"arms\[1\]: URDF .*arm1\.urdf: joint .* is revolute about \[0\.0, 1\.0, 0\.0\]"):
        pycoop.load_scenario(_seed_as_urdf(tmp_path, tilt))
