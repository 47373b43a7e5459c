"""Every kind of page pinlocal writes, rendered offline in headless Chromium and checked on its pixels.

Pages: the analysis scene of screw models (folded 4-bar, double-Watt) and of
robots drawn with their meshes (corpus 5-bar and delta, when the corpus is
present).  Checks on the screenshot: the linkage is drawn (non-background
pixels), the camera fits it (its pixels span a large part of the picture, not
a blob), the singular part shows in its highlight colour where there is one
and not where there is none, and the shown curve's colour is there.

``.ci/run`` installs Debian's chromium and sets ``PINLOCAL_REQUIRE_BROWSER=1``:
there a missing browser is a failure, not a skip.
"""
import os
import shutil
import subprocess
import tempfile

import numpy as np
import pytest

import pinlocal
from conftest import SHARED_CORPUS
from pinlocal.motions import candidate_motions
from pinlocal.viz import primitives as pr
from pinlocal.viz.meshcat_scene import scene_html


def browser():
    for exe in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        p = shutil.which(exe)
        if p:
            return p
    return None


def render(html: str, tmp_path, size=(1000, 700), budget_ms=1300, fragment: str = "") -> np.ndarray:
    """Screenshot (H, W, 3) floats in [0, 1] of a page opened offline (any network access fails).

    ``fragment`` is appended to the page's URL (e.g. ``"#curve=1"``).
    """
    exe = browser()
    if exe is None:
        if os.environ.get("PINLOCAL_REQUIRE_BROWSER"):
            pytest.fail("PINLOCAL_REQUIRE_BROWSER is set but no Chromium/Chrome is installed")
        pytest.skip("no headless Chromium/Chrome installed")
    page = tmp_path / "page.html"
    page.write_text(html, encoding="utf-8")
    shot = tmp_path / "shot.png"
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run",
           "--host-resolver-rules=MAP * ~NOTFOUND",
           f"--user-data-dir={tempfile.mkdtemp(dir=tmp_path)}", f"--screenshot={shot}",
           f"--window-size={size[0]},{size[1]}", f"--virtual-time-budget={budget_ms}", page.as_uri() + fragment]
    try:
        subprocess.run(cmd, capture_output=True, timeout=120)
    except subprocess.TimeoutExpired:
        pytest.fail("headless browser did not finish in 120 s")
    assert shot.exists(), "no screenshot written"
    import matplotlib.image as mpimg
    return mpimg.imread(str(shot))[..., :3]


def drawn_mask(img: np.ndarray, legend_box=(0, 0, 470, 230)) -> np.ndarray:
    """Pixels that differ from the page's background gradient (white at the top to (0.86, 0.88, 0.91))."""
    H = img.shape[0]
    t = np.linspace(0, 1, H)[:, None, None]
    bg = (1 - t) * np.ones(3) + t * np.array([0.86, 0.88, 0.91])
    mask = np.max(np.abs(img - bg), axis=-1) > 0.08
    x0, y0, x1, y1 = legend_box
    mask[y0:y1, x0:x1] = False           # the legend overlay
    return mask


def hue_near(img: np.ndarray, color: int, cos_min: float = 0.95, saturation: float = 0.12) -> int:
    """Drawn pixels (legend excluded) tinted like ``color``.

    A pixel's tint is its deviation from its own grey level; it counts when the
    tint points the way ``color``'s does (cosine >= ``cos_min``) and is strong
    enough.  Shading scales the tint and translucent blending over grey shrinks
    it, neither turns it, so lit, shadowed and see-through faces count alike.
    """
    c = np.array(pr.rgb(color))
    want = c - c.mean()
    tint = img - img.mean(axis=-1, keepdims=True)
    size = np.linalg.norm(tint, axis=-1)
    cos = (tint @ want) / (np.where(size > 0, size, np.inf) * np.linalg.norm(want))
    return int(np.count_nonzero((cos >= cos_min) & (size > saturation) & drawn_mask(img)))


def _corpus(name):
    path = os.path.join(SHARED_CORPUS, name, "robot.urdf")
    if not os.path.exists(path):
        pytest.skip("robot corpus not available")
    from pinlocal.assembly import assemble
    return assemble(pinlocal.load(path))


def _analysis_page(make):
    def page(tmp_path):
        m = make()
        return scene_html(m, motions=candidate_motions(m, steps=10))
    return page


def _cli_page(*argv):
    """A page as ``pinlocal show ... --html`` writes it (with the actuation layer when inputs are known)."""
    def page(tmp_path):
        from pinlocal.cli import main
        out = tmp_path / "cli.html"
        assert main(["show", *argv, "--steps", "10", "--html", str(out)]) == 0
        return out.read_text(encoding="utf-8")
    return page


def _scan_page(*argv):
    """The page of ``pinlocal scan ... --html``."""
    def page(tmp_path):
        from pinlocal.cli import main
        out = tmp_path / "scan.html"
        assert main(["scan", *argv, "--html", str(out)]) == 0
        return out.read_text(encoding="utf-8")
    return page


def _model(name):
    return lambda: pinlocal.load(pinlocal.model_path(name))


# page -> (writer, singular part expected (None: page without that layer), colours that must show, must not)
_BLUE, _GREEN, _RED = pr.palette(3)
PAGES = {
    "four_bar": (_analysis_page(_model("four_bar")), True, [_BLUE], [_GREEN, _RED]),
    "double_watt": (_analysis_page(_model("double_watt")), True, [_BLUE], [_GREEN, _RED]),
    "corpus_5bar": (_analysis_page(lambda: _corpus("5bar_linkage")), False, [_BLUE], [_GREEN, _RED]),
    "corpus_delta": (_analysis_page(lambda: _corpus("robot_delta")), False, [_BLUE], [_GREEN, _RED]),
    # actuation layer: green input sleeves (pinlocal.viz.actuation_scene.INPUT_COLOR) on joints 1 and 5
    "five_bar_actuated": (_cli_page(pinlocal.model_path("five_bar"), "--inputs", "1,5"), False, [_BLUE, _GREEN],
                          [_RED]),
    # scan path page: the singular configurations met along the path as red copies (no singular-part layer)
    "scan_change_point_four_bar": (_scan_page(pinlocal.model_path("change_point_four_bar"),
                                              "--sweep", "A=0:6.283185307179586:21", "--branch", "1,1"),
                                   None, [_RED], [_GREEN]),
}


@pytest.mark.parametrize("name", sorted(PAGES))
def test_page_renders_offline_and_explains(name, tmp_path):
    write, singular, present, absent = PAGES[name]
    img = render(write(tmp_path), tmp_path)
    mask = drawn_mask(img)
    assert mask.mean() > 0.02, f"{name}: almost nothing drawn ({mask.mean():.3f})"
    ys, xs = np.nonzero(mask)
    span = max(np.ptp(xs) / img.shape[1], np.ptp(ys) / img.shape[0])
    assert span > 0.45, f"{name}: the linkage covers only {span:.2f} of the view (camera not fitted)"
    magenta = hue_near(img, pr.HIGHLIGHT)
    if singular:
        assert magenta > 150, f"{name}: singular part not highlighted ({magenta} px)"
    elif singular is False:
        assert magenta < 30, f"{name}: highlight colour at a regular point ({magenta} px)"
    shown = hue_near(img, present[0])
    assert shown > 1000, f"{name}: the shown curve's colour is missing ({shown} px)"
    for c in present[1:]:
        assert hue_near(img, c) > 300, f"{name}: colour {c:06x} missing"
    # the next curves' colours are not shown: one curve at a time (colours further down the palette,
    # purple and cyan, also arise from blending the blue copy with magenta joints and highlights)
    for c in absent:
        assert hue_near(img, c) < 0.2 * shown, f"{name}: colour {c:06x} present"


def test_the_other_curve_is_selectable(tmp_path):
    """The four-bar page opened on its second curve: its colour shows, the first curve's does not."""
    m = pinlocal.load(pinlocal.model_path("four_bar"))
    html = scene_html(m, motions=candidate_motions(m, steps=10))
    first = render(html, tmp_path)
    second = render(html, tmp_path, fragment="#curve=1")
    for img, on, off in ((first, _BLUE, _GREEN), (second, _GREEN, _BLUE)):
        shown, hidden = hue_near(img, on), hue_near(img, off)
        assert shown > 1000 and hidden < 0.2 * shown, (shown, hidden)
