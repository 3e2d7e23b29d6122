"""The default rig's workspace, its type I and type II singularity curves, and the circle.

For the usual working mode (elbows outward) and each assembly mode region: the reachable
area, the type I curves (a chain stretched or folded: |sin theta2| = 0 or |sin theta4| = 0,
the reach circles about A and C), the type II curve (links 2 and 4 aligned,
sin(phi4 - phi2) = 0), and the paper's 0.1 m circle with the linkage at its start.

    python examples/python/workspace.py [--out docs/img]
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import fivebar  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img", help="where the PNG goes")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    fb = fivebar.FiveBar.default()
    mode = fivebar.OUTWARD
    xs = np.linspace(-0.5, 0.5, 801)
    ys = np.linspace(-0.5, 0.5, 801)
    gx, gy = np.meshgrid(xs, ys)
    pts = np.column_stack([gx.ravel(), gy.ravel()])

    # The mask-style query picks the reachable points; the batch calls then never fail.
    ok = fb.reachable(pts, mode)
    measures = np.full((len(pts), 3), np.nan)
    measures[ok] = fb.singularity_at(pts[ok], mode)
    signed_type2 = np.full(len(pts), np.nan)
    signed_type2[ok] = fb.assembly_at(pts[ok], mode) * measures[ok, 2]
    type1 = np.fmin(measures[:, 0], measures[:, 1]).reshape(gx.shape)
    signed_type2 = signed_type2.reshape(gx.shape)

    fig, ax = plt.subplots(figsize=(8, 7.5))
    im = ax.pcolormesh(
        1e3 * gx, 1e3 * gy, np.fmin(type1, np.abs(signed_type2)), cmap="Greens", vmin=0, vmax=1,
        shading="auto",
    )
    fig.colorbar(im, ax=ax, label="smallest singularity measure (mode (1, -1))")

    # Type I: the reach circles of each chain (stretched and folded).
    phase = np.linspace(0, 2 * np.pi, 400)
    a, c = np.array(fb.a), np.array(fb.C)
    for centre, (la, lb), name, color in ((a, (fb.l1, fb.l2), "A", "C1"), (c, (fb.l3, fb.l4), "C", "C4")):
        for r, style in ((la + lb, "-"), (abs(la - lb), "--")):
            ax.plot(
                1e3 * (centre[0] + r * np.cos(phase)),
                1e3 * (centre[1] + r * np.sin(phase)),
                color + style,
                lw=1.2,
                label=f"type I, chain at {name} {'stretched' if style == '-' else 'folded'}",
            )
    # Type II: where the signed measure changes sign inside the workspace.
    cs = ax.contour(1e3 * gx, 1e3 * gy, signed_type2, levels=[0.0], colors="C3", linewidths=1.5)
    ax.plot([], [], "C3", label="type II (links 2 and 4 aligned)")
    del cs

    circle = fivebar.Circle.paper(2.0)
    cx, cy = circle.center
    r = circle.diameter / 2
    ax.plot(1e3 * (cx + r * np.cos(phase)), 1e3 * (cy + r * np.sin(phase)), "C0", lw=2,
            label="the paper's circle (0.1 m)")

    # The linkage at the circle's start, for scale.
    p0 = np.array(circle.sample(0.0)[0])
    t1, t3 = fb.inverse_kinematics(p0, mode)
    b = a + fb.l1 * np.array([np.cos(t1), np.sin(t1)])
    d = c + fb.l3 * np.array([np.cos(t3), np.sin(t3)])
    chain = np.array([a, b, p0, d, c]) * 1e3
    ax.plot(chain[:, 0], chain[:, 1], "k-o", lw=2, ms=4, label="linkage at the start")
    ax.plot(1e3 * np.array([a[0], c[0]]), [0, 0], "k-", lw=4)

    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_aspect("equal")
    ax.set_xlim(-500, 500)
    ax.set_ylim(-500, 500)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left", fontsize=7)
    ax.set_title("Workspace of the default rig, elbows outward (1, -1)")
    fig.tight_layout()
    path = args.out / "python-workspace.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    share = ok.mean() * (xs[-1] - xs[0]) * (ys[-1] - ys[0])
    print(f"reachable area in mode {mode}: {share * 1e4:.1f} cm^2")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
