"""Write the fish-like contour shipped as src/lateralline/data/fish.csv.

Run:  python scripts/make_fish.py

A symmetric, fish-like top view of unit length: half-thickness
``h(x) = A sqrt(x) (1 - x)^1.3`` with ``A = 0.26`` (maximum thickness 18 % of the
length at x = 0.28, a rounded head, a concave taper to a cusped tail), 121 points per
side with cosine spacing in x, counter-clockwise from the tail (Selig order).
"""

from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parent.parent / "src" / "lateralline" / "data" / "fish.csv"


def main():
    beta = np.linspace(0.0, np.pi, 121)
    x = 0.5 * (1.0 - np.cos(beta))
    h = 0.26 * np.sqrt(x) * (1.0 - x) ** 1.3
    xs = np.concatenate([x[::-1], x[1:]])
    ys = np.concatenate([h[::-1], -h[1:]])
    lines = ["# fish-like contour: h(x) = 0.26 sqrt(x) (1 - x)^1.3, unit length; scripts/make_fish.py", "x,y"]
    lines += [f"{a:.6f},{b:.6f}" for a, b in zip(xs, ys)]
    OUT.write_text("\n".join(lines) + "\n")
    print(f"wrote {OUT} ({xs.size} points, max thickness {2 * h.max():.3f} at x = {x[np.argmax(h)]:.3f})")


if __name__ == "__main__":
    main()
