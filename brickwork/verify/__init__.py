"""``brickwork check``: re-read a written output folder and verify it.

One module per family of checks - ``solids`` (each file on its own),
``joints`` (neighbour overlap, tab clearance), ``budget`` (volume balance),
``bed`` (printer bed fit) - and ``check`` to run them all once over the loaded
meshes.
"""
