"""The table builder: grids, contact slots, the build, its output rule and the chunked writer.

``grid`` (pose and creep grids), ``slots`` (contacts to slots), ``output`` (where a build
writes, the rule for an existing table; imports nothing heavy), ``writer`` (zarr / HDF5),
``build`` (tasks, runners, assembly). Layout and names: `lookup.format`, docs/FORMAT.md.
"""
