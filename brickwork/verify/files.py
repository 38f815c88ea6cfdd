"""The designer's and the printer's files list exactly the manifest's units.

* ``model.3dm`` (read back with rhino3dm): one mesh object per manifest id, named
  by the id, on the layer of its typology, with user strings ``row``, ``column``,
  ``typology`` and ``plate`` equal to the manifest's;
* ``plates/plate-NN.3mf`` (read with lib3mf, the 3MF consortium's library, when it
  is installed; else with the standard library's XML parser): the names of each
  plate's build items are the ids the manifest puts on that plate, in order, and
  every unit is on exactly one plate (:func:`plate_names`, used by
  :func:`brickwork.verify.bed.check_plates`).

A file the build wrote (the manifest's ``deliverables``) that is missing fails the
check; a file the build did not write (a skipped deliverable, or a folder from
before the manifest recorded them) is reported as not checked.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

RHINO_FILE = "model.3dm"


def written(manifest: dict, name: str):
    """True/False: the build did/did not write deliverable ``name``; None when the manifest does not say."""
    done = manifest.get("deliverables")
    if not isinstance(done, list):
        return None
    return name in done


def check_rhino(out_dir, manifest: dict):
    """``model.3dm`` against the manifest; returns ``(figures, failures)``."""
    from brickwork.export.folder import plate_of

    path = Path(out_dir) / RHINO_FILE
    failures: list[str] = []
    if not path.is_file():
        if written(manifest, "rhino"):
            return {"checked": False, "file": RHINO_FILE}, [f"rhino: {RHINO_FILE} is missing (the build wrote it)"]
        return {"checked": False, "file": RHINO_FILE, "why": "not written by this build"}, []
    import rhino3dm

    f = rhino3dm.File3dm.Read(str(path))
    if f is None:
        return {"checked": True, "file": RHINO_FILE}, [f"rhino: cannot read {RHINO_FILE} with rhino3dm"]
    layers = {layer.Index: layer.Name for layer in f.Layers}
    meshes: dict[str, list] = {}
    for obj in f.Objects:
        if isinstance(obj.Geometry, rhino3dm.Mesh):
            a = obj.Attributes
            meshes.setdefault(a.Name, []).append((layers.get(a.LayerIndex), dict(a.GetUserStrings())))
    ids = [u["id"] for u in manifest["units"]]
    known = set(ids)
    for e in manifest["units"]:
        found = meshes.get(e["id"], [])
        if not found:
            failures.append(f"rhino: {e['id']} is in the manifest but {RHINO_FILE} has no mesh named {e['id']}")
            continue
        if len(found) > 1:
            failures.append(f"rhino: {e['id']} is {len(found)} meshes in {RHINO_FILE}, not one")
        layer, strings = found[0]
        if layer != e["typology"]:
            failures.append(f"rhino: {e['id']} is on layer {layer!r} of {RHINO_FILE}, not on its typology's "
                            f"layer {e['typology']!r}")
        plate = plate_of(e)
        want = {"row": str(e["row"]), "column": str(e["column"]), "typology": e["typology"],
                "plate": "-" if plate is None else str(plate)}
        for key, value in want.items():
            if strings.get(key) != value:
                failures.append(f"rhino: {e['id']}: user string {key} is {strings.get(key)!r} in {RHINO_FILE}, "
                                f"the manifest says {value!r}")
    for name in sorted(n for n in meshes if n not in known):
        failures.append(f"rhino: {RHINO_FILE} holds a unit mesh named {name!r} that is not in the manifest")
    figures = {"checked": True, "file": RHINO_FILE, "meshes": sum(len(v) for v in meshes.values()),
               "units": len(ids)}
    return figures, failures


def _names_lib3mf(path: Path) -> list[str]:
    import lib3mf

    model = lib3mf.get_wrapper().CreateModel()
    model.QueryReader("3mf").ReadFromFile(str(path))
    names = []
    items = model.GetBuildItems()
    while items.MoveNext():
        names.append(items.GetCurrent().GetObjectResource().GetName())
    return names


def _names_xml(path: Path) -> list[str]:
    import xml.etree.ElementTree as ET
    import zipfile

    from brickwork.job.threemf import MODEL_PATH, NS

    objects, items = {}, []
    with zipfile.ZipFile(path) as zf, zf.open(MODEL_PATH) as fh:
        for _, el in ET.iterparse(fh, events=("end",)):
            if el.tag == f"{{{NS}}}object":
                objects[el.get("id")] = el.get("name")
                el.clear()
            elif el.tag == f"{{{NS}}}item":
                items.append(el.get("objectid"))
    return [objects.get(i) for i in items]


def _read_errors() -> tuple:
    import xml.etree.ElementTree as ET
    import zipfile

    errors = [OSError, KeyError, zipfile.BadZipFile, ET.ParseError]
    try:
        import lib3mf
    except ImportError:
        pass
    else:
        errors.append(lib3mf.ELib3MFException)
    return tuple(errors)


READ_ERRORS = _read_errors()   # what the 3MF readers raise on a broken file


def reader() -> str:
    """The 3MF reader :func:`plate_names` uses: "lib3mf" when installed, else "xml"."""
    try:
        import lib3mf  # noqa: F401
    except ImportError:
        return "xml"
    return "lib3mf"


def plate_names(path, how: str | None = None) -> list[str]:
    """Names of the objects of a 3MF file's build items, in build order (see :func:`reader`).

    Raises OSError / ValueError-like errors of the reader when the file cannot be read.
    """
    how = how or reader()
    return _names_lib3mf(Path(path)) if how == "lib3mf" else _names_xml(Path(path))


def duplicates(names) -> list[str]:
    return sorted(n for n, k in Counter(names).items() if k > 1)


__all__ = ["check_rhino", "plate_names", "reader", "written", "READ_ERRORS", "RHINO_FILE"]
