"""The double-Watt linkage at its cusp: meshcat page, c-space projections, two nearby configurations.

Reproduces the seed's figures DoubleWattCSpace1 (x1-x5 and x1-x2 projections of
V^2, here together with the true c-space V traced on f_l = I) and
DoubleWattConfigs (two nearby configurations the linkage reaches from the cusp
q0, one on each half-branch; both half-branches leave q0 along the same
tangent ray).

Usage::

    python examples/show_double_watt.py [OUTDIR]      # default: ./double_watt_out

Writes OUTDIR/double_watt.html (offline meshcat page with both motions
animated), OUTDIR/cusp_x1_x5.png, OUTDIR/projection_x1_x2.png and
OUTDIR/two_configurations.png.
"""
import os
import sys

import numpy as np

import pinlocal
from pinlocal.motions import candidate_motions
from pinlocal.viz.meshcat_scene import scene_html
from pinlocal.viz.plots import draw_configurations, draw_section, section_curves


def main(outdir: str = "double_watt_out") -> int:
    os.makedirs(outdir, exist_ok=True)
    m = pinlocal.load(pinlocal.model_path("double_watt"))
    motions = candidate_motions(m, steps=30, step_size=0.02)
    a, b = motions.motions[:2]
    print(f"{len(motions.motions)} half-branches, tangent rays agree to cos = {a.tangent @ b.tangent:.6f}")
    for mo in motions.motions:
        print(f"  {mo.label}: {len(mo.q) - 1} steps, closure residual <= {np.max(mo.residuals):.1e}")

    with open(os.path.join(outdir, "double_watt.html"), "w", encoding="utf-8") as fh:
        fh.write(scene_html(m, motions=motions))

    for (i, j), name in (((0, 4), "cusp_x1_x5.png"), ((0, 1), "projection_x1_x2.png")):
        sec = section_curves(m, (i, j), motions=motions, order=2, window=0.5)
        draw_section(sec, m, os.path.join(outdir, name))

    # seed fig. DoubleWattConfigs: one configuration on each half-branch, at distance ~0.3 from q0
    k = 15
    draw_configurations(m, [a.q[k], b.q[k]],
                        [f"a) {a.label} (red), |q - q0| = {np.linalg.norm(a.q[k] - a.q[0]):.2f}",
                         f"b) {b.label} (blue), |q - q0| = {np.linalg.norm(b.q[k] - b.q[0]):.2f}"],
                        os.path.join(outdir, "two_configurations.png"),
                        title="Two nearby configurations reached from the cusp q0 (grey)")
    print(f"wrote {outdir}/double_watt.html, cusp_x1_x5.png, projection_x1_x2.png, two_configurations.png")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
