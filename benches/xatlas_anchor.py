"""xatlas on the meshes the geometry bench wrote: the anchor of the lightmap unwrap.

Run by `cargo bench --bench geometry -- unwrap` when CUPOLA_XATLAS_PYTHON names a Python that
has the xatlas bindings (`python3 -m venv /tmp/xatlas && /tmp/xatlas/bin/pip install xatlas
numpy`). The bench writes a mesh and the unwrap's settings to a folder; this script unwraps it
with xatlas at the same density, padding and largest chart, on its default chart options,
writes the lightmap coordinate of every triangle corner (in the order of the index list) to
`corners.f32`, and prints one line of JSON: the atlas's size, its charts, xatlas's own
utilisation and the seconds it took.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np
import xatlas


def main(folder: Path) -> None:
    positions = np.fromfile(folder / "positions.f32", dtype="<f4").reshape(-1, 3)
    indices = np.fromfile(folder / "indices.u32", dtype="<u4").reshape(-1, 3)
    settings = json.loads((folder / "settings.json").read_text())
    atlas = xatlas.Atlas()
    atlas.add_mesh(positions, indices)
    chart_options = xatlas.ChartOptions()
    pack_options = xatlas.PackOptions()
    pack_options.texels_per_unit = settings["texels_per_metre"]
    pack_options.padding = settings["padding"]
    pack_options.max_chart_size = settings["max_chart_size"]
    pack_options.bruteForce = settings["brute_force"]
    start = time.perf_counter()
    atlas.generate(chart_options, pack_options)
    seconds = time.perf_counter() - start
    if atlas.atlas_count != 1:
        raise SystemExit(f"xatlas made {atlas.atlas_count} atlases, the bench compares one")
    vertex_of, out_indices, uvs = atlas[0]
    # Corner k of the output must be corner k of the input (xatlas keeps the triangles'
    # order and splits vertices only).
    if not (vertex_of[out_indices.reshape(-1)] == indices.reshape(-1)).all():
        raise SystemExit("xatlas reordered the triangles")
    uvs[out_indices.reshape(-1)].astype("<f4").tofile(folder / "corners.f32")
    print(
        json.dumps(
            {
                "width": atlas.width,
                "height": atlas.height,
                "charts": atlas.chart_count,
                "utilization": float(atlas.utilization),
                "seconds": seconds,
            }
        )
    )


if __name__ == "__main__":
    main(Path(sys.argv[1]))
