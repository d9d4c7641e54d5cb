"""File input and output: the run records' description (schema), HDF5 results, atomic JSON
and VTU (meshio lives only here); every writer is atomic."""
