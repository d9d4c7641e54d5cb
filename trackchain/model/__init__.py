"""The Exudyn multibody vehicle, the only code that builds an ``mbs``: the layout (pure
numpy), the assembly, the contact laws and model (pure numpy), the step coupling, the
recorder, the solver settings and the time integration."""
