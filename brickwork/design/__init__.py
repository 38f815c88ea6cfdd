"""Design files: TOML -> validated, immutable :class:`Design` values (mm inside).

Public API::

    load_design(path | None, overrides=None) -> Design   # None: the built-in default shell
    design_to_dict(design) -> dict                      # JSON-able, mm, resolved
    design_from_dict(d) -> Design                       # exact inverse (from a manifest)
    PRINTERS                                            # printer profiles by name
"""

from brickwork.design.model import (
    MAX_UNITS,
    ConnectorSpec,
    Design,
    FormSpec,
    GridSpec,
    PrinterSpec,
    UnitSpec,
)
from brickwork.design.printers import DEFAULT_PRINTER, PRINTERS
from brickwork.design.schema import (
    FORM_KINDS,
    OVERRIDE_KEYS,
    design_from_dict,
    design_from_raw,
    design_to_dict,
    load_design,
    slugify,
)

__all__ = [
    "MAX_UNITS", "ConnectorSpec", "Design", "FormSpec", "GridSpec", "PrinterSpec", "UnitSpec",
    "DEFAULT_PRINTER", "PRINTERS", "FORM_KINDS", "OVERRIDE_KEYS",
    "design_from_dict", "design_from_raw", "design_to_dict", "load_design", "slugify",
]
