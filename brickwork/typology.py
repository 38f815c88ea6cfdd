"""The nine unit typologies of the thesis (section 3.4) and unit ids.

Row 0 is the bottom row. A single row counts as the bottom row (B), a single
column as the left end (L). On a surface that wraps in u there are no left or
right ends, so every unit is an in-between unit of its row.
"""

from __future__ import annotations

TYPOLOGIES = ("TLE", "TIB", "TRE", "MLE", "IB", "MRE", "BLE", "BIB", "BRE")


def typology(row: int, column: int, rows: int, columns: int, closed_u: bool = False) -> str:
    """Thesis class of the unit at (row, column) in a rows x columns grid."""
    if row == 0:
        vertical = "B"
    elif row == rows - 1:
        vertical = "T"
    else:
        vertical = "M"
    if closed_u:
        horizontal = "IB"
    elif column == 0:
        horizontal = "LE"
    elif column == columns - 1:
        horizontal = "RE"
    else:
        horizontal = "IB"
    if vertical == "M":
        return "IB" if horizontal == "IB" else "M" + horizontal
    return vertical + horizontal


def row_letters(row: int) -> str:
    """0 -> "A", 25 -> "Z", 26 -> "AA" (spreadsheet style; A is the bottom row)."""
    if row < 0:
        raise ValueError("row must be >= 0")
    letters = ""
    n = row + 1
    while n:
        n, rem = divmod(n - 1, 26)
        letters = chr(ord("A") + rem) + letters
    return letters


def unit_id(row: int, column: int) -> str:
    """Id engraved on the unit: row letters then the 1-based column, e.g. "A1", "C12"."""
    return f"{row_letters(row)}{column + 1}"


def parse_unit_id(text: str) -> tuple[int, int]:
    """Inverse of :func:`unit_id`; raises ValueError for a malformed id."""
    i = 0
    while i < len(text) and text[i].isalpha():
        i += 1
    letters, digits = text[:i], text[i:]
    if not letters or not letters.isupper() or not digits.isdigit() or int(digits) < 1:
        raise ValueError(f"not a unit id: {text!r} (expected row letters and a column number, e.g. 'B12')")
    row = 0
    for ch in letters:
        row = row * 26 + (ord(ch) - ord("A") + 1)
    return row - 1, int(digits) - 1
