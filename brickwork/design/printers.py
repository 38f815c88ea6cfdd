"""Printer profiles: build volume and the default connector clearance.

``PRINTERS[name]`` is a :class:`~brickwork.design.model.PrinterSpec` (mm).
The tolerance is the clearance per side that a tab needs in its notch on that
printer; it is the default of ``[connectors] tolerance``.
"""

from __future__ import annotations

from brickwork.design.model import PrinterSpec
from brickwork.lengths import IN

DEFAULT_PRINTER = "zprinter-400"

PRINTERS: dict[str, PrinterSpec] = {
    # Z Corporation ZPrinter 310/400 class powder printer used in Griffith's thesis
    # (2006, section 3.3.7): build volume 8 x 10 x 8 in (Z Corp specification sheet),
    # connector clearance 0.0154 in per side found by the thesis's fit tests.
    "zprinter-400": PrinterSpec(
        name="zprinter-400",
        bed=(8 * IN, 10 * IN, 8 * IN),
        tolerance=0.0154 * IN,
        technology="powder",
    ),
    # Z Corp Z510: 10 x 14 x 8 in build volume (Z Corp specification sheet); its finer
    # 600 x 540 dpi resolution (thesis 3.3.7) halves the clearance to 0.0077 in.
    "zprinter-z510": PrinterSpec(
        name="zprinter-z510",
        bed=(10 * IN, 14 * IN, 8 * IN),
        tolerance=0.0077 * IN,
        technology="powder",
    ),
    # Prusa MK4: 250 x 210 x 220 mm build volume (Prusa Research specification);
    # 0.20 mm per side is the usual clearance for press-free fits with a 0.4 mm nozzle.
    "prusa-mk4": PrinterSpec(
        name="prusa-mk4",
        bed=(250.0, 210.0, 220.0),
        tolerance=0.20,
        technology="fdm",
    ),
    # Bambu Lab X1 Carbon: 256 x 256 x 256 mm build volume (Bambu Lab specification);
    # 0.15 mm per side: its dimensional accuracy is a little better than typical FDM.
    "bambu-x1c": PrinterSpec(
        name="bambu-x1c",
        bed=(256.0, 256.0, 256.0),
        tolerance=0.15,
        technology="fdm",
    ),
    # A cautious profile for an unknown FDM printer: 200 mm cube (fits most desktop
    # machines), 0.25 mm per side clearance.
    "generic-fdm": PrinterSpec(
        name="generic-fdm",
        bed=(200.0, 200.0, 200.0),
        tolerance=0.25,
        technology="fdm",
    ),
    # A cautious profile for a mid-size MSLA resin printer (e.g. the 143 x 89 x 175 mm
    # class of 6-inch-screen machines); 0.10 mm per side clearance.
    "generic-resin": PrinterSpec(
        name="generic-resin",
        bed=(143.0, 89.0, 175.0),
        tolerance=0.10,
        technology="resin",
    ),
}
