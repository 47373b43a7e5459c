"""Visualisation: generated geometry, meshcat scene and offline page, plots.

References: the seed's double-Watt figure (joint points read off the screws by
hand, bodies of the two Watt linkages and link VIII); the TOML files' own
"point" fields for concurrent (spherical/universal) joint anchors; rigid-body
consistency (every joint is carried to the same place by both of its bodies,
which holds only on V); the seed's x1-x2 quartic of V^2 (double-Watt); the
seed's cone of the folded 4-bar. Pages in headless Chromium: tests/test_pages.py.
"""
import base64
import os
import re
import subprocess
import sys
import urllib.request

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

import numpy as np
import pytest

import pinlocal
from pinlocal.cli import main
from pinlocal.motions import candidate_motions
from pinlocal.viz.geometry import body_placements, joint_lines, linkage_geometry
from pinlocal.viz.meshcat_scene import network_references, scene_html
from pinlocal.viz.plots import draw_section, parse_vars, section_curves


def _model(name):
    return pinlocal.load(pinlocal.model_path(name))


# ------------------------------------------------------------------ geometry

def test_double_watt_bodies_and_anchors_from_loops():
    m = _model("double_watt")
    g = linkage_geometry(m)
    names = m.joint_names
    got = sorted(tuple(sorted(names[j] for j in b.joints)) for b in g.bodies)
    # seed fig. DoubleWatt: ground (1, 4, 5, 8), two Watt linkages with ternary links, link VIII (9-10)
    want = sorted([("1", "4", "5", "8"), ("1", "2"), ("2", "3", "9"), ("3", "4"), ("5", "6"),
                   ("10", "6", "7"), ("7", "8"), ("10", "9")])
    assert got == want
    assert g.bodies[g.ground].joints == tuple(sorted(m.joint_index(x) for x in ("1", "4", "5", "8")))
    # joint points: Y = (0,0,1, y, -x, 0) for an axis along z through (x, y)
    pts = {"1": (0, 0), "2": (-1, 0), "3": (-2, -1), "4": (-3, -1), "5": (0, 0), "6": (1, 0),
           "7": (2, -1), "8": (3, -1), "9": (-1.5, -0.5), "10": (1.5, -0.5)}
    for name, (x, y) in pts.items():
        np.testing.assert_allclose(g.anchors[m.joint_index(name)], [x, y, 0], atol=1e-12)
    assert g.normal is not None and abs(g.normal[2]) == 1


def test_concurrent_axes_anchor_at_their_common_point():
    path = pinlocal.model_path("stewart_gough")
    with open(path, "rb") as fh:
        raw = tomllib.load(fh)
    m = pinlocal.load(path)
    g = linkage_geometry(m)
    for spec in raw["joint"]:
        if spec.get("type", "revolute") == "revolute":
            p = np.array([float(eval_frac(v)) for v in spec["point"]])
            np.testing.assert_allclose(g.anchors[m.joint_index(spec["name"])], p, atol=1e-9)


def eval_frac(v):
    from fractions import Fraction
    return Fraction(v) if isinstance(v, str) else v


@pytest.mark.parametrize("name", ["four_bar", "double_watt", "slider_crank"])
def test_bodies_carry_each_joint_to_one_place_along_motions(name):
    m = _model(name)
    g = linkage_geometry(m)
    ms = candidate_motions(m, steps=10)
    assert ms.motions
    for mo in ms.motions:
        for q in mo.q[[0, -1]]:
            G = body_placements(g, m, q)
            for j, (a, b) in enumerate(g.joint_bodies):
                if m.joints[j].type == "prismatic":
                    continue    # the anchor slides along the guide
                pa = G[a] @ np.r_[g.anchors[j], 1]
                pb = G[b] @ np.r_[g.anchors[j], 1]
                assert np.linalg.norm(pa - pb) < 1e-8
    # off V the bodies do not fit together: the check above is not vacuous
    G = body_placements(g, m, m.configuration() + 0.3)
    gaps = [np.linalg.norm(G[a] @ np.r_[g.anchors[j], 1] - G[b] @ np.r_[g.anchors[j], 1])
            for j, (a, b) in enumerate(g.joint_bodies)]
    assert max(gaps) > 1e-3


def test_joint_lines_one_bar_per_pair_of_distinct_anchors():
    g = linkage_geometry(_model("double_watt"))
    per_body = {}
    for i, a, b in joint_lines(g):
        per_body[i] = per_body.get(i, 0) + 1
    sizes = {g.bodies[i].name: k for i, k in per_body.items()}
    # ternary links are triangles; the ground has 3 distinct points (1 and 5 coincide)
    assert sizes["ground"] == 3
    assert sorted(sizes.values()) == [1, 1, 1, 1, 1, 3, 3, 3]


# ------------------------------------------------------------------ scene and page

def _commands(html):
    import umsgpack
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


@pytest.fixture(scope="module")
def double_watt_page():
    m = _model("double_watt")
    ms = candidate_motions(m, steps=12)
    return m, ms, scene_html(m, motions=ms)


def test_page_is_self_contained(double_watt_page):
    _, _, html = double_watt_page
    assert html.lstrip().lower().startswith("<!doctype html>")
    assert network_references(html) == []
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", html)
    assert "pinlocal-legend" in html
    assert network_references('<script src="https://cdn.example/x.js">') == ["https://cdn.example/x.js"]


def test_animation_frames_close_the_loops_and_start_at_q0(double_watt_page):
    from pinlocal.viz.groups import motion_groups
    m, ms, html = double_watt_page
    cmds = _commands(html)
    anims = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anims) == 1
    clips = {a["path"]: a["clip"] for a in anims[0]["animations"]}
    g = linkage_geometry(m)
    G0 = body_placements(g, m, m.configuration())
    groups, _ = motion_groups(ms)
    assert len(groups) == 1            # the cusp: both half-branches are one curve through q0
    for grp in groups:
        folder = "/meshcat/pinlocal/motions/" + grp.label
        # the body placements of every frame, as the viewer will set them
        tracks = {}
        for i, b in enumerate(g.bodies):
            clip = clips[f"{folder}/{b.name}"]
            pos = next(t for t in clip["tracks"] if t["name"] == ".position")["keys"]
            quat = next(t for t in clip["tracks"] if t["name"] == ".quaternion")["keys"]
            tracks[i] = [(np.array(p["value"]), np.array(qq["value"])) for p, qq in zip(pos, quat)]
        frames = len(tracks[0])
        # out and back along each of the two half-branches
        assert frames == sum(2 * (len(ms.motions[i].q) - 1) for i in grp.members)
        for i in tracks:
            np.testing.assert_allclose(tracks[i][0][0], G0[i][:3, 3], atol=1e-12)   # starts at q0
        for f in range(frames):
            T = {}
            for i, track in tracks.items():
                p, quat = track[f]
                x, y, z, w = quat
                R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                              [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                              [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
                T[i] = (R, p)
            for j, (a, b) in enumerate(g.joint_bodies):
                pa = T[a][0] @ g.anchors[j] + T[a][1]
                pb = T[b][0] @ g.anchors[j] + T[b][1]
                assert np.linalg.norm(pa - pb) < 1e-7, (grp.label, f, m.joint_names[j])
        assert max(m.closure_residual(q) for q in grp.frames) < 1e-9


# ------------------------------------------------------------------ plots

def test_four_bar_section_two_curves_four_half_branches():
    m = _model("four_bar")
    sec = section_curves(m, (0, 1), motions=candidate_motions(m, steps=0, step_size=0.4 / 60), order=2,
                         window=0.4)
    V = sec.of_kind("V")
    assert len(V) == 4
    for c in V:
        assert np.all(c.x[0] == 0) and np.max(c.residuals) < 1e-9
        assert np.max(np.abs(c.x[-1][[0, 1]])) > 0.39          # traced out to the window
    T = np.array([c.tangent for c in V])
    # half-branches pair up into 2 smooth curves through q0 (opposite tangents), the seed's two lines
    pairs = {(i, int(np.argmin(T @ T[i]))) for i in range(4)}
    assert all(T[i] @ T[j] < -0.999 for i, j in pairs) and len({frozenset(p) for p in pairs}) == 2
    assert len(sec.of_kind("V^nu")) == 4


def test_double_watt_section_cusp_and_seed_quartic():
    m = _model("double_watt")
    sec = section_curves(m, (0, 1), motions=candidate_motions(m, steps=0, step_size=0.02), order=2,
                         window=0.5, step_size=0.02)
    V = sec.of_kind("V")
    assert len(V) == 2 and V[0].tangent @ V[1].tangent > 0.999    # one tangent ray: a cusp
    Vnu = sec.of_kind("V^nu")
    assert len(Vnu) == 2

    def seed_quartic(x1, x2):   # the seed's projection of V^2 to the x1-x2 plane
        return (x1**4 + 4*x1**3*x2 + 6*x1**2*x2**2 + 4*x1*x2**3 + x2**4 - 8*x1**3 - 20*x1**2*x2
                - 16*x1*x2**2 - 4*x2**3 + 24*x1**2 + 24*x1*x2 + 8*x2**2 + 8*x1 + 8*x2)
    for c in Vnu:
        assert len(c.x) > 20 and np.all(c.x[0] == 0)
        assert np.max(np.abs(seed_quartic(c.x[:, 0], c.x[:, 1]))) < 1e-7
    # the true c-space differs from V^2 away from q0 (the quartic is not satisfied there)
    assert max(np.max(np.abs(seed_quartic(c.x[:, 0], c.x[:, 1]))) for c in V) > 1e-3


def test_draw_section_writes_png_and_svg(tmp_path):
    m = _model("four_bar")
    sec = section_curves(m, (0, 2), motions=candidate_motions(m, steps=0, step_size=0.3 / 60), order=2,
                         window=0.3)
    png = draw_section(sec, m, str(tmp_path / "f.png"))
    svg = draw_section(sec, m, str(tmp_path / "f.svg"))
    assert open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    text = open(svg, encoding="utf-8").read()
    assert "<svg" in text and "joint 1" in text and "joint 3" in text


def test_parse_vars():
    m = _model("double_watt")
    assert parse_vars("x1,x5", m) == (0, 4)
    assert parse_vars("1, 10", m) == (0, 9)      # joint names
    for bad in ("x1", "x1,x1", "x1,x11", "x1,foo"):
        with pytest.raises(pinlocal.ModelError):
            parse_vars(bad, m)


# ------------------------------------------------------------------ command line

def test_cli_plot_and_show(tmp_path, capsys):
    dw = pinlocal.model_path("double_watt")
    out = tmp_path / "cusp.png"
    assert main(["plot", dw, "--vars", "x1,x5", "--order", "2", "--out", str(out), "--window", "0.3"]) == 0
    assert out.stat().st_size > 1000
    page = tmp_path / "fb.html"
    assert main(["show", pinlocal.model_path("four_bar"), "--html", str(page)]) == 0
    assert network_references(page.read_text(encoding="utf-8")) == []
    capsys.readouterr()
    assert main(["plot", dw, "--vars", "x1,x99", "--out", str(out)]) == 2
    assert main(["plot", dw, "--vars", "x1,x5", "--out", str(tmp_path / "f.pdf")]) == 2
    assert main(["show", str(tmp_path / "missing.toml"), "--html", str(page)]) == 2
    err = capsys.readouterr().err
    assert "x99" in err and "f.pdf" in err and "Traceback" not in err


def test_show_serves_the_scene_until_terminated_and_stops_its_server():
    proc = subprocess.Popen([sys.executable, "-m", "pinlocal.cli", "show", pinlocal.model_path("four_bar")],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    url = ""
    try:
        url = proc.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url, timeout=20) as resp:
            assert resp.status == 200 and "MeshCat" in resp.read().decode("utf-8", "replace")
    finally:
        proc.terminate()
        assert proc.wait(timeout=20) == 0
    # meshcat's server (a separate session) went down with it
    with pytest.raises(OSError):
        urllib.request.urlopen(url, timeout=5)


def test_draw_configurations_of_the_two_cusp_half_branches(tmp_path):
    from pinlocal.viz.plots import draw_configurations
    m = _model("double_watt")
    ms = candidate_motions(m, steps=8, step_size=0.03)
    a, b = ms.motions
    out = draw_configurations(m, [a.q[-1], b.q[-1]], ["a", "b"], str(tmp_path / "two.png"))
    assert open(out, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    # two different nearby configurations, both closed, both ~0.24 from q0
    assert np.linalg.norm(a.q[-1] - b.q[-1]) > 0.05
    for mo in (a, b):
        assert m.closure_residual(mo.q[-1]) < 1e-9
        assert np.linalg.norm(mo.q[-1]) == pytest.approx(0.24, rel=0.2)
    with pytest.raises(pinlocal.UnsupportedError):
        draw_configurations(_model("bennett"), [np.zeros(4)], ["x"], str(tmp_path / "b.png"))


from conftest import SHARED_CORPUS

CORPUS = os.path.join(SHARED_CORPUS, "5bar_linkage", "robot.urdf")


@pytest.mark.skipif(not os.path.exists(CORPUS), reason="robot corpus not available")
def test_robot_scene_uses_its_own_meshes():
    from pinlocal.assembly import assemble
    m = assemble(pinlocal.load(CORPUS))
    assert m.robot is not None and len(m.robot.visual_model().geometryObjects) > 0
    ms = candidate_motions(m, steps=3)
    html = scene_html(m, motions=ms)
    assert network_references(html) == []
    cmds = _commands(html)
    meshes = [c for c in cmds if c["type"] == "set_object" and "/pinlocal/linkage/visuals/" in c["path"]]
    assert len(meshes) == len(m.robot.visual_model().geometryObjects)
    anims = [c for c in cmds if c["type"] == "set_animation"]
    assert anims and all("/visuals/" in a["path"] for a in anims[0]["animations"])
    for mo in ms.motions:
        assert np.max(mo.residuals) < 1e-9 and np.all(mo.q[0] == m.configuration())
