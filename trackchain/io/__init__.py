"""File input and output (JSON, VTU); every writer is atomic."""
