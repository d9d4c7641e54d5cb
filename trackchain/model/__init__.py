"""The Exudyn multibody vehicle (the only code that builds an ``mbs``). Not yet built."""
