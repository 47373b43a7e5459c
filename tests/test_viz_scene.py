"""Pictures that explain: the singular part, the curves shown, colours, label placement, camera fit.

References: the folded 4-bar (all four joints on one line: any three are
dependent, so every joint is in the rank drop) against a generic 4-bar and
the 5-bar at a regular point (no rank drop); the seed's branch structure
(4-bar: two smooth branches crossing; double-Watt: one cusp curve); the
pinhole camera model for the fitted view; box geometry for the labels.
"""
import re

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import pinlocal
from pinlocal.motions import candidate_motions
from pinlocal.singular_part import singular_part
from pinlocal.viz import primitives as pr
from pinlocal.viz.groups import motion_groups, point_kind


def _model(name):
    return pinlocal.load(pinlocal.model_path(name))


def test_singular_part_folded_four_bar_is_every_joint_generic_has_none():
    fb = singular_part(_model("four_bar"))
    assert fb.defect == 1 and fb.joints == (0, 1, 2, 3)
    for name in ("generic_four_bar", "five_bar", "slider_crank"):
        s = singular_part(_model(name))
        assert s.defect == 0 and s.joints == ()


def test_singular_part_finds_one_folded_loop_of_two():
    # a folded 4-bar (joints 1-4 on the x axis) sharing its ground with a generic 4-bar (joints 5-8):
    # only the folded loop's joints take part in the rank drop
    def rev(name, x, y, bodies):
        return {"name": name, "axis": [0, 0, 1], "point": [x, y, 0], "bodies": bodies}
    from pinlocal.io.toml_model import mechanism_from_dict
    doc = {"name": "folded + generic", "joint": [
        rev("1", 1, 0, ["ground", "a"]), rev("2", 2, 0, ["a", "b"]), rev("3", 1, 0, ["b", "c"]),
        rev("4", 0, 0, ["c", "ground"]),
        rev("5", 5, 0, ["ground", "d"]), rev("6", 5, 1, ["d", "e"]), rev("7", 7, 2, ["e", "f"]),
        rev("8", 8, 0, ["f", "ground"])]}
    m = mechanism_from_dict(doc, "two.toml")
    s = singular_part(m)
    assert s.defect == 1
    assert [m.joint_names[j] for j in s.joints] == ["1", "2", "3", "4"]


def test_groups_are_the_curves_of_v_through_q0():
    fb = candidate_motions(_model("four_bar"), steps=6)
    groups, skipped = motion_groups(fb)
    assert skipped == [] and len(groups) == 2
    for g in groups:
        a, b = (fb.motions[i] for i in g.members)
        assert a.smooth and b.smooth and a.tangent @ b.tangent < -0.999     # one smooth branch through q0
        assert "smooth branch" in g.kind
        np.testing.assert_array_equal(g.frames[0], fb.q0)
        assert len(g.frames) == 2 * (len(a.q) - 1) + 2 * (len(b.q) - 1)
    # branch 1 of the folded 4-bar moves only joints 1 and 3 (links 2 and 4 stay: seed's x2 = x4 = 0 line)
    assert sorted(g.moving for g in groups) == [(0, 1, 2, 3), (0, 2)]
    dw = candidate_motions(_model("double_watt"), steps=6)
    (g,), _ = motion_groups(dw)
    assert g.kind.startswith("cusp") and len(g.members) == 2
    five = candidate_motions(_model("five_bar"), steps=4)
    groups, _ = motion_groups(five)
    assert len(groups) == 2 and all("both senses" in g.kind for g in groups)
    assert point_kind(five).startswith("regular point") and "2-dimensional" in point_kind(five)
    tri = candidate_motions(_model("flat_triangle"), steps=4)
    assert motion_groups(tri)[0] == [] and point_kind(tri).startswith("isolated")


def test_palette_never_repeats_and_avoids_the_highlight():
    for k in (1, 8, 16, 17, 60):
        c = pr.palette(k)
        assert len(c) == k == len(set(c)) and pr.HIGHLIGHT not in c


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 14), st.integers(0, 10_000))
def test_labels_do_not_overlap(k, seed):
    rng = np.random.default_rng(seed)
    P = np.c_[rng.normal(size=(k, 2)) * 0.3, np.zeros(k)]
    P[1] = P[0]                                   # coincident joints too
    texts = [f"j{i}*" * (1 + i % 3) for i in range(k)]
    h = 0.1
    right, up = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    C = pr.place_labels(P, texts, right, up, h)
    boxes = [(c @ right, c @ up, 0.3 * h * len(t), 0.6 * h) for c, t in zip(C, texts)]
    for i in range(k):
        for j in range(i):
            xi, yi, wi, hi = boxes[i]
            xj, yj, wj, hj = boxes[j]
            assert abs(xi - xj) >= wi + wj - 1e-12 or abs(yi - yj) >= hi + hj - 1e-12


@settings(max_examples=30, deadline=None)
@given(st.floats(1e-3, 1e3), st.integers(0, 10_000))
def test_fitted_camera_sees_every_point(size, seed):
    rng = np.random.default_rng(seed)
    P = rng.normal(size=(30, 3)) * size + rng.normal(size=3) * 5 * size
    d = rng.normal(size=3)
    v = pr.fit_view(P, d)
    cam = v.centre + v.distance * v.direction
    t = np.tan(np.deg2rad(75) / 2)
    for p in P:
        rel = p - cam
        depth = -rel @ v.direction
        assert depth > 0
        assert abs(rel @ v.up) <= t * depth * (1 + 1e-9)
        assert abs(rel @ v.right) <= 1.25 * t * depth * (1 + 1e-9)
    # and it is not far away: the box fills the view in one of its directions (margin 1.12)
    C = (P - v.centre) @ np.c_[v.right, v.up]
    fill = max(np.ptp(C[:, 1]) / 2 / t, np.ptp(C[:, 0]) / 2 / (1.25 * t))
    depth_half = np.ptp(P @ v.direction) / 2
    assert v.distance <= depth_half + 1.12 * fill * (1 + 1e-9)


def _commands(html):
    import base64
    import umsgpack
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_four_bar_page_one_curve_visible_distinct_colours_kind_of_point():
    from pinlocal.viz.meshcat_scene import scene_html
    m = _model("four_bar")
    html = scene_html(m, motions=candidate_motions(m, steps=6))
    hidden = {c["path"] for c in _commands(html) if c["type"] == "set_property" and c["property"] == "visible"
              and c["value"] is False and "/motions/" in c["path"]}
    assert hidden == {"/meshcat/pinlocal/motions/B"}
    legend = html[html.index('id="pinlocal-legend"'):]
    assert "bifurcation" in legend and "singular part" in legend
    swatches = re.findall(r'name="pinlocal-motion".*?background:(#[0-9a-f]{6})', legend)
    assert len(swatches) == 2 == len(set(swatches))
    assert "pinlocalShow(1)" in legend and "function pinlocalShow" in html
    # joints 1 and 3 share a place: one label "1*, 3*"
    labels = [c["path"] for c in _commands(html) if c["type"] == "set_object" and "/labels/" in c["path"]]
    assert sorted(p.rsplit("/", 1)[1] for p in labels) == ["1_3", "2", "4"]


# ------------------------------------------------------------------ static pictures (matplotlib, no browser)

def _pixels(path):
    import matplotlib.image as mpimg
    return mpimg.imread(str(path))[..., :3]


def _has_color(img, c, tol=0.06, min_count=20):
    rgb = np.array(pr.rgb(c))
    return int(np.count_nonzero(np.all(np.abs(img - rgb) < tol, axis=-1))) >= min_count


def test_picture_of_the_folded_four_bar(tmp_path):
    from pinlocal.viz.picture import scene_picture
    m = _model("four_bar")
    info = scene_picture(m, str(tmp_path / "fb.png"), motions=candidate_motions(m, steps=8))
    assert info.panels == ["A", "B"] and len(set(info.colors)) == 2 and info.singular_joints == [0, 1, 2, 3]
    img = _pixels(tmp_path / "fb.png")
    assert _has_color(img, pr.HIGHLIGHT)                       # the singular joints
    for c in info.colors:                                      # each curve's joint paths, in its colour
        assert _has_color(img, c)
    five = _model("five_bar")
    info = scene_picture(five, str(tmp_path / "five.svg"), motions=candidate_motions(five, steps=4))
    text = (tmp_path / "five.svg").read_text(encoding="utf-8")
    assert info.singular_joints == [] and "regular point" in text
    scene_picture(five, str(tmp_path / "five.png"), motions=candidate_motions(five, steps=4))
    assert not _has_color(_pixels(tmp_path / "five.png"), pr.HIGHLIGHT, min_count=1)   # nothing singular


def test_cli_show_png(tmp_path, capsys):
    from pinlocal.cli import main
    out = tmp_path / "dw.png"
    assert main(["show", pinlocal.model_path("double_watt"), "--png", str(out), "--steps", "6"]) == 0
    assert open(out, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    capsys.readouterr()
    assert main(["show", pinlocal.model_path("double_watt"), "--png", str(tmp_path / "x.pdf")]) == 2
    assert main(["show", pinlocal.model_path("double_watt"), "--png", str(tmp_path / "no" / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "x.pdf" in err and "no/x.png" in err and "Traceback" not in err


@pytest.mark.skipif(not __import__("os").path.isdir(__import__("conftest").SHARED_CORPUS),
                    reason="robot corpus not available")
def test_picture_of_a_robot_uses_its_meshes(tmp_path):
    import os
    from conftest import SHARED_CORPUS
    from pinlocal.assembly import assemble
    from pinlocal.viz.picture import scene_picture
    m = assemble(pinlocal.load(os.path.join(SHARED_CORPUS, "5bar_linkage", "robot.urdf")))
    info = scene_picture(m, str(tmp_path / "r.png"), motions=candidate_motions(m, steps=4))
    img = _pixels(tmp_path / "r.png")
    # the meshes cover a good part of the panels (the background is white)
    assert np.mean(np.any(img < 0.9, axis=-1)) > 0.05
    assert len(info.panels) == 3 and info.singular_joints == []


# ------------------------------------------------------------------ c-space plots

@pytest.mark.parametrize("name, variables", [("five_bar", (0, 1)), ("four_bar", (0, 1)), ("five_bar", (1, 3))])
def test_section_rays_match_their_curves_and_colours_do_not_repeat(name, variables):
    from pinlocal.viz.plots import curve_pairs, section_curves, section_figure, tangent_ray
    m = _model(name)
    R = 0.3
    sec = section_curves(m, variables, motions=candidate_motions(m, steps=0, step_size=R / 60), order=2, window=R)
    V = sec.of_kind("V")
    rays = 0
    for c in V:
        end = tangent_ray(c, variables, R)
        if end is None:
            continue
        rays += 1
        # the traced curve leaves q0 along its ray: compare with its first secants (|x| <~ 0.03)
        k = max(1, min(len(c.x) - 1, 3))
        sec_dir = c.x[k][list(variables)]
        if np.linalg.norm(sec_dir) < 1e-3 * np.linalg.norm(c.x[k]):
            continue                                    # moves (almost) orthogonally to this plane
        cosang = float(sec_dir @ end) / (np.linalg.norm(sec_dir) * np.linalg.norm(end))
        assert cosang > 0.995, (c.label, cosang)
        # and is drawn to the first-order prediction at the curve's own length (or the window)
        assert np.max(np.abs(end)) <= R * (1 + 1e-12)
    assert rays >= 2
    pairs = curve_pairs(V)
    assert sorted(i for p in pairs for i in p) == list(range(len(V)))
    fig = section_figure(sec, m)
    handles, labels = fig.axes[0].get_legend_handles_labels()
    colours = [h.get_color() for h, t in zip(handles, labels) if t.startswith("V:")]
    assert len(colours) == len(pairs) == len(set(colours))
    import matplotlib.pyplot as plt
    plt.close(fig)


def test_build_scene_on_a_pinocchio_meshcat_visualizer():
    import pinocchio as pin
    from pinocchio.visualize import MeshcatVisualizer
    from pinlocal.viz.meshcat_scene import _visualizer, build_scene
    m = _model("four_bar")
    with _visualizer(quiet=True) as vis:
        viz = MeshcatVisualizer(pin.Model(), pin.GeometryModel(), pin.GeometryModel())
        viz.initViewer(viewer=vis)
        info = build_scene(viz, m, motions=candidate_motions(m, steps=4))
        html = vis.static_html()
    assert [g.label for g in info.groups] == ["A", "B"]
    assert "/meshcat/pinlocal/motions/A" in str(_commands(html))


def test_unresolved_kernel_directions_are_never_called_smooth():
    # a MotionSet as candidate_motions returns it at a point whose germ the analysis did not resolve:
    # kernel directions with smooth=None, one of them with no point of V found along it
    from pinlocal.motions import Motion, MotionSet
    q0 = np.zeros(3)
    e1, e2 = np.eye(3)[0], np.eye(3)[1]
    path = lambda d: np.array([q0, 0.1 * d, 0.2 * d])
    ms = MotionSet(q0, 1, np.eye(3)[:, :2], [
        Motion("+ker 1", e1, None, "kernel", path(e1), np.zeros(3), True),
        Motion("-ker 1", -e1, None, "kernel", path(-e1), np.zeros(3), True),
        Motion("+ker 2", e2, None, "kernel", q0[None, :], np.zeros(1), False),
        Motion("-ker 2", -e2, None, "kernel", path(-e2), np.zeros(3), False)], "singular", 2, "")
    groups, skipped = motion_groups(ms)
    assert skipped == ["+ker 2: no point of V found along it (not a motion)"]
    assert [g.members for g in groups] == [(0, 1), (3,)]
    assert all("smooth" not in g.kind and "not a classified branch" in g.kind for g in groups)
    assert "tracing stopped early" in groups[1].kind
    assert point_kind(ms).startswith("singular point")


def test_curves_agree_with_the_analysis_components():
    import dataclasses
    from pinlocal.viz.groups import components_note, scene_plan
    for name in ("four_bar", "double_watt"):
        m = _model(name)
        a = pinlocal.analyze(m)
        plan = scene_plan(m, motions=candidate_motions(m, steps=4), analysis=a)
        assert components_note(plan.groups, a) == "" and not any("component" in s for s in plan.skipped)
        # a disagreement is said, not hidden
        wrong = dataclasses.replace(a, components=[{"dimension": 1, "smooth": True}] * 3)
        assert "3 smooth" in components_note(plan.groups, wrong)
