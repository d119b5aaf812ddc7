"""Chart: one meshed grain (shapes/grain_55mm.wkt at L = 5.5 mm): the particles (Voronoi cells
clipped to the outline, coloured by area) and the interfaces (shared edges, width ~ length).

    /usr/bin/python3 studies/mesh_grain.py      # writes docs/figures/mesh_grain.png
"""
import numpy as np

from common import FIGURES, pyplot
from mesh_common import SCRATCH_MESH, mesh


def main():
    plt = pyplot()
    from matplotlib.collections import LineCollection, PolyCollection

    summary, particles, interfaces = mesh("shapes/grain_55mm.wkt", 0.0055, SCRATCH_MESH / "grain")
    mm = 1e3
    polygons = [particles["points"][c] * mm for c in particles["cells"]]
    area = particles["data"]["area"] * 1e6  # mm^2
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2))

    ax = axes[0]
    cells = PolyCollection(polygons, array=area, cmap="viridis", edgecolors="white", linewidths=0.8)
    ax.add_collection(cells)
    fig.colorbar(cells, ax=ax, label="particle area [mm$^2$]", shrink=0.8)
    centroids = np.array([p.mean(axis=0) for p in polygons])
    for k, c in enumerate(centroids):
        ax.text(c[0], c[1], str(k), fontsize=5, ha="center", va="center", color="white")
    ax.set_title(f"{summary['particles']} particles, outline {summary['outline_area'] * 1e4:.2f} cm$^2$")

    ax = axes[1]
    segments = [interfaces["points"][c] * mm for c in interfaces["cells"]]
    length = interfaces["data"]["length"] * mm
    outline_cells = PolyCollection(polygons, facecolors="#eeeeee", edgecolors="#bbbbbb", linewidths=0.5)
    ax.add_collection(outline_cells)
    lines = LineCollection(segments, array=length, cmap="plasma", linewidths=1.0 + 2.0 * length / length.max())
    ax.add_collection(lines)
    fig.colorbar(lines, ax=ax, label="interface length [mm]", shrink=0.8)
    ax.set_title(f"{summary['interfaces']} interfaces (glued shared edges)")

    d = summary["equivalent_diameter"]
    fig.suptitle("fracture mesh shapes/grain_55mm.wkt --particle-size 0.0055 --seed 1: "
                 f"equivalent diameter {d['min'] * mm:.2f} / {d['mean'] * mm:.2f} / {d['max'] * mm:.2f} mm "
                 "(min / mean / max)", fontsize=9)
    for ax in axes:
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
    fig.tight_layout()
    out = FIGURES / "mesh_grain.png"
    fig.savefig(out, dpi=150)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
