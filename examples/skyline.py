"""Write a city-skyline SVG of a given size (a tall mural for the lift example).

    python skyline.py WIDTH_M HEIGHT_M OUT.svg [SEED]

Buildings of random widths and heights (the tallest reaches HEIGHT_M), each outlined with rows of
windows; deterministic for a seed. Units in the SVG are millimetres.
"""

import sys

import numpy as np


def skyline(width: float, height: float, seed: int = 0) -> str:
    rng = np.random.default_rng(seed)
    w_mm, h_mm = width * 1000.0, height * 1000.0
    paths = []
    x = 0.0
    tallest = False
    while x < w_mm - 1.0:
        bw = min(float(rng.uniform(350, 800)), w_mm - x)
        bh = h_mm if not tallest and x + bw > w_mm * 0.4 else float(rng.uniform(0.35, 0.9)) * h_mm
        tallest = tallest or bh == h_mm
        top = h_mm - bh
        paths.append(f"M{x:.1f} {h_mm:.1f} V{top:.1f} H{x + bw:.1f} V{h_mm:.1f}")
        cols = max(1, int(bw // 160))
        rows = max(1, int((bh - 120) // 260))
        ww = (bw - 60 * (cols + 1)) / cols
        for r in range(rows):
            wy = top + 80 + r * 260
            for c in range(cols):
                wx = x + 60 + c * (ww + 60)
                if rng.random() < 0.8:
                    paths.append(f"M{wx:.1f} {wy:.1f} h{ww:.1f} v140 h{-ww:.1f} Z")
        x += bw
    body = "\n".join(f'  <path d="{d}" fill="none" stroke="#000"/>' for d in paths)
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{w_mm:.0f}mm" height="{h_mm:.0f}mm" '
            f'viewBox="0 0 {w_mm:.0f} {h_mm:.0f}">\n{body}\n</svg>\n')


if __name__ == "__main__":
    width, height, out = float(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
    seed = int(sys.argv[4]) if len(sys.argv) > 4 else 0
    with open(out, "w") as f:
        f.write(skyline(width, height, seed))
