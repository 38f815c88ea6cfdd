"""The print job: print orientation per technology, bed fit, plate packing and 3MF plates.

``orientation`` (how a unit lies on the bed), ``packing`` (units onto as few
plates as possible), ``threemf`` (the plate files), ``plates`` (the build's
"plates" deliverable), ``bedfit`` (grid estimates before building:
``[grid] fit = "bed"`` and refusing cells larger than the bed), ``reprint``
(``brickwork reprint``).
"""
