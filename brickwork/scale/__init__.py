"""Running a build's units elsewhere than in local worker processes (issue 5: Dask)."""
