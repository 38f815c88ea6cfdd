"""One colour per unit typology, shared by the .3dm layers, the GLB materials and the guide.

The nine typologies of the thesis (section 3.4, colour-coded in its figure 3.43)
get nine distinct colours. The exact hues of the thesis figure are not
reproduced; these are the ten-colour "tab10" palette of matplotlib/Tableau
minus its grey (kept for the design surface), chosen because it is made to be
told apart on screen and in print. Rows share nothing in hue so a row's three
classes never look alike.
"""

from __future__ import annotations

from brickwork.typology import TYPOLOGIES

# sRGB, 8 bits per channel
TYPOLOGY_COLOURS: dict[str, tuple[int, int, int]] = {
    "TLE": (31, 119, 180),    # blue
    "TIB": (23, 190, 207),    # cyan
    "TRE": (148, 103, 189),   # purple
    "MLE": (44, 160, 44),     # green
    "IB": (188, 189, 34),     # olive
    "MRE": (140, 86, 75),     # brown
    "BLE": (214, 39, 40),     # red
    "BIB": (255, 127, 14),    # orange
    "BRE": (227, 119, 194),   # pink
}
SURFACE_COLOUR = (127, 127, 127)  # grey: the design surface

TYPOLOGY_NAMES = {
    "TLE": "top left end", "TIB": "top in-between", "TRE": "top right end",
    "MLE": "middle left end", "IB": "in-between", "MRE": "middle right end",
    "BLE": "bottom left end", "BIB": "bottom in-between", "BRE": "bottom right end",
}

assert tuple(TYPOLOGY_COLOURS) == TYPOLOGIES
assert len(set(TYPOLOGY_COLOURS.values())) == len(TYPOLOGIES)


def hex_colour(rgb: tuple[int, int, int]) -> str:
    """``(214, 39, 40)`` -> ``"#d62728"``."""
    return "#{:02x}{:02x}{:02x}".format(*rgb)


def text_colour(rgb: tuple[int, int, int]) -> str:
    """Black or white, whichever reads better on ``rgb`` (WCAG relative luminance)."""
    return "#000000" if relative_luminance(rgb) > 0.179 else "#ffffff"


def srgb_to_linear(c8: int) -> float:
    """One 8-bit sRGB channel -> linear light in [0, 1] (glTF base colours are linear)."""
    c = c8 / 255.0
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def relative_luminance(rgb: tuple[int, int, int]) -> float:
    r, g, b = (srgb_to_linear(c) for c in rgb)
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


__all__ = ["TYPOLOGY_COLOURS", "TYPOLOGY_NAMES", "SURFACE_COLOUR", "hex_colour", "text_colour",
           "srgb_to_linear", "relative_luminance"]
