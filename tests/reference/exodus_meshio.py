"""Prints what meshio reads from an Exodus II file, as JSON, for
tests/test_exodus_reader.cpp: the point count and some coordinates, the
cells per block (type, count, first cell's 0-based nodes), and every point
and cell array (components, minimum, maximum, first tuples)."""
import json
import sys
import warnings

import meshio
import numpy as np


def summary(values):
    values = np.asarray(values, dtype=float)
    if values.ndim == 1:
        values = values[:, None]
    return {
        "components": int(values.shape[1]),
        "tuples": int(values.shape[0]),
        "min": float(values.min()) if values.size else 0.0,
        "max": float(values.max()) if values.size else 0.0,
        "first": values[:3].ravel().tolist(),
    }


with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    mesh = meshio.read(sys.argv[1], file_format="exodus")
out = {
    "points": int(len(mesh.points)),
    "first_point": mesh.points[0].tolist(),
    "last_point": mesh.points[-1].tolist(),
    "blocks": [{"type": b.type, "count": int(len(b.data)), "first": b.data[0].tolist()} for b in mesh.cells],
    "point_data": {k: summary(v) for k, v in mesh.point_data.items()},
    "cell_data": {k: summary(np.concatenate([np.asarray(x, dtype=float) for x in v])) for k, v in mesh.cell_data.items()},
}
print(json.dumps(out))
