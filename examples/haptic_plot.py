"""Force against penetration of the haptic example's virtual wall, at 400 Hz and 1 kHz.

Reads the samples `cargo run --release --example haptic` writes to runs/haptic.csv and
draws the motors' force at P along the wall normal against the true penetration, one panel
per control rate, with the commanded spring K_wall * penetration for reference. Needs only
numpy and matplotlib.

    python3 examples/haptic_plot.py [--csv runs/haptic.csv] [--out docs/img/haptic.png]
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--csv", type=Path, default=ROOT / "runs" / "haptic.csv")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img" / "haptic.png")
    args = ap.parse_args()
    data = np.genfromtxt(args.csv, delimiter=",", names=True)
    rates = sorted(set(data["rate_hz"]))
    fig, axes = plt.subplots(1, len(rates), figsize=(5 * len(rates), 4), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, rate in zip(axes, rates):
        d = data[data["rate_hz"] == rate]
        k = d["k_wall"][0]
        pen = 1e3 * d["penetration_m"]
        ax.plot(pen, d["force_n"], lw=0.8, label="rendered (motors' force at P)")
        ax.plot(pen, d["hand_n"], lw=0.8, alpha=0.7, label="hand")
        x = np.linspace(0, max(pen.max(), 1e-3), 50)
        ax.plot(x, k * x * 1e-3, "k--", lw=0.8, label=f"K_wall = {k:.0f} N/m")
        ax.set_title(f"{rate:.0f} Hz control")
        ax.set_xlabel("penetration (mm)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("force along the wall normal (N)")
    axes[0].legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
