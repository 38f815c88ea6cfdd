"""Writers and readers of brickwork's output files (STL, manifest)."""
