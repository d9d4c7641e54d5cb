"""Finite element model of one track link: hex8 mesh, matrices, modes and stress modes."""
