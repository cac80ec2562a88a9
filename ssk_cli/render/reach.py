"""Picture of a reach map: the top-down view of the paper's Fig. 6(b), or a 3-D scatter."""

from __future__ import annotations

import numpy as np


def render_reach(art, view: str = "top", title: str | None = None, **options):
    """Top view: projected reachable cells (darker = reachable at more heights), the coverage
    circle C, the base circle B, the base footprint and the heading arrow. ``view="3d"``: the
    reachable cells in 3-D with the slab planes."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, FancyArrow, Rectangle

    from ..robot.embedded import of_reach

    cells = np.asarray(art.cells, dtype=float)
    heading = f"reach map: slab {art.z_min:.2f}..{art.z_max:.2f} m, cone {art.cone_deg:g} deg"
    if view == "3d":
        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
        if len(cells):
            ax.scatter(cells[:, 0], cells[:, 1], cells[:, 2], c=cells[:, 2], cmap="viridis", s=6, depthshade=False)
        span = max(np.abs(cells[:, :2]).max() if len(cells) else 1.0, art.base_radius) + art.resolution
        xx, yy = np.meshgrid([-span, span], [-span, span])
        for z in (art.z_min, art.z_max):
            ax.plot_surface(xx, yy, np.full_like(xx, z), color="grey", alpha=0.15)
        from .style import label_3d_axes

        label_3d_axes(ax, [-span, -span, art.z_min], [span, span, art.z_max])
        ax.set_xlabel("x (m, forward)")
        ax.set_title(title or heading)
        return fig
    fig, ax = plt.subplots(figsize=(7.5, 6.5))
    length, width = of_reach(art).footprint_size
    res = art.resolution
    xs = [-art.base_radius, art.base_radius, art.coverage_offset - art.coverage_radius,
          art.coverage_offset + art.coverage_radius]
    ys = [-art.base_radius, art.base_radius, -art.coverage_radius, art.coverage_radius]
    if len(cells):
        xs += [cells[:, 0].min(), cells[:, 0].max()]
        ys += [cells[:, 1].min(), cells[:, 1].max()]
    x_lim = (min(xs) - 2 * res, max(xs) + 2 * res)
    y_lim = (min(ys) - 2 * res, max(ys) + 2 * res)
    ax.set_xlim(*x_lim)
    ax.set_ylim(*y_lim)
    ax.set_aspect("equal")
    if len(cells):
        cols, counts = np.unique(np.round(cells[:, :2] / res).astype(np.int64), axis=0, return_counts=True)
        xy = cols * res
        tested = art.tested_cells if art.tested_cells is not None and len(art.tested_cells) else cells
        levels = len(np.unique(np.round(tested[:, 2], 6)))
        # one square per grid column, sized to the cell in display points
        points_per_metre = 72 * 5.0 / max(x_lim[1] - x_lim[0], y_lim[1] - y_lim[0])
        size = (0.85 * res * points_per_metre) ** 2
        sc = ax.scatter(xy[:, 0], xy[:, 1], c=counts / max(levels, 1), cmap="Greens", vmin=0, vmax=1,
                        s=size, marker="s", edgecolors="none")
        fig.colorbar(sc, ax=ax, label="share of slab heights reachable", shrink=0.8)
    ax.add_patch(Rectangle((-length / 2, -width / 2), length, width, fill=False, ec="0.3", lw=1.2,
                           label="base footprint"))
    ax.add_patch(Circle((0, 0), art.base_radius, fill=False, ec="black", lw=1.5,
                        label=f"B: r = {art.base_radius:.2f} m"))
    ax.add_patch(Circle((art.coverage_offset, 0), art.coverage_radius, fill=False, ec="gold", lw=2.0,
                        label=f"C: r = {art.coverage_radius:.2f} m at x = {art.coverage_offset:.2f} m"))
    ax.add_patch(FancyArrow(0, 0, 0.35, 0, width=0.02, color="magenta", label="heading"))
    ax.set_xlabel("x (m, base forward)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or heading)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, fontsize=8, frameon=False)
    return fig
