"""Read a 3MF plate back with lib3mf (the 3MF consortium's reference library)."""

from __future__ import annotations

import numpy as np

UNIT_NAMES = {0: "micron", 1: "millimeter", 2: "centimeter", 3: "inch", 4: "foot", 5: "meter"}


def read_plate(path) -> dict:
    """{"unit": str, "warnings": int, "objects": [{"name", "V" (n, 3), "F" (m, 3), "M" (4, 3), "placed" (n, 3),
    "manifold": bool}]} with one entry per build item, in build order."""
    import lib3mf

    wrapper = lib3mf.get_wrapper()
    model = wrapper.CreateModel()
    reader = model.QueryReader("3mf")
    reader.SetStrictModeActive(True)
    reader.ReadFromFile(str(path))
    unit = UNIT_NAMES[int(model.GetUnit())]
    objects = []
    items = model.GetBuildItems()
    while items.MoveNext():
        item = items.GetCurrent()
        t = item.GetObjectTransform()
        M = np.array([[t.Fields[i][j] for j in range(3)] for i in range(4)], dtype=np.float64)
        mesh = model.GetMeshObjectByID(item.GetObjectResourceID())
        V = np.array([list(p.Coordinates) for p in mesh.GetVertices()], dtype=np.float64)
        F = np.array([list(t.Indices) for t in mesh.GetTriangleIndices()], dtype=np.int64)
        objects.append({"name": mesh.GetName(), "V": V, "F": F, "M": M, "placed": V @ M[:3] + M[3],
                        "manifold": bool(mesh.IsManifoldAndOriented())})
    return {"unit": unit, "warnings": int(reader.GetWarningCount()), "objects": objects}
