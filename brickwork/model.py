"""The resolved model: a Design with its Surface and Grid (contract stub, filled in by the core).

``Model.from_design(design)`` builds the surface and the grid;
``Model.from_manifest(manifest)`` rebuilds the same model from a written
``manifest.json`` (used by ``brickwork check``, which re-reads files and only
needs the nominal cells from the recorded design).
"""

from __future__ import annotations
