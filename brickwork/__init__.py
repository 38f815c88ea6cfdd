"""brickwork: design surface -> grid -> interlocking, labelled, printable units.

Pipeline (each stage hands the next an immutable value)::

    design file -> Design -> Surface -> Grid -> UnitJob (per cell) -> mesh -> files -> check

All lengths inside the library are millimetres; inches and other units are
converted at the edges (design files, output files).
"""

__version__ = "0.1.0"
