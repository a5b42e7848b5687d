"""Embree on the triangles and rays the geometry bench wrote: the anchor of the baker's rays.

Run by `cargo bench --bench geometry -- lighting` when CUPOLA_EMBREE_PYTHON names a Python
that has embreex (`python3 -m venv /tmp/embree && /tmp/embree/bin/pip install embreex numpy`).
The bench writes the mesh and the rays to a folder; this script builds Embree's scene over
them, casts them one ray at a time on this one thread, closest hit and then any hit (best of
five passes, as the bench times its own), and prints one line of JSON.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np
from embreex import rtcore_scene, mesh_construction


def main(folder: Path) -> None:
    positions = np.fromfile(folder / "positions.f32", dtype="<f4").reshape(-1, 3)
    indices = np.fromfile(folder / "indices.u32", dtype="<u4").reshape(-1, 3).astype(np.int32)
    origins = np.fromfile(folder / "origins.f32", dtype="<f4").reshape(-1, 3)
    directions = np.fromfile(folder / "directions.f32", dtype="<f4").reshape(-1, 3)
    scene = rtcore_scene.EmbreeScene()
    mesh_construction.TriangleMesh(scene, positions, indices)
    # The first query commits (builds) the scene; it is not timed.
    hits = int((scene.run(origins, directions) >= 0).sum())
    result = {"triangles": len(indices), "rays": len(origins), "hits": hits}
    for name, query in (("closest", "INTERSECT"), ("any", "OCCLUDED")):
        best, cpu_share = 0.0, 0.0
        for _ in range(5):
            wall, cpu = time.perf_counter(), time.process_time()
            scene.run(origins, directions, query=query)
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            if len(origins) / wall > best:
                best, cpu_share = len(origins) / wall, cpu / wall
        result[name] = best / 1e6
        # Above 1 would mean Embree used more than this thread.
        result[name + "_threads"] = round(cpu_share, 2)
    print(json.dumps(result))


if __name__ == "__main__":
    main(Path(sys.argv[1]))
