"""The contact of the links with the wheels, the ground and the side stops, in one room.

- :mod:`~trackchain.model.contact.laws`: the contact laws and the road's geometry (pure
  numpy functions);
- :mod:`~trackchain.model.contact.states`: the bodies' states and the forces (the shared
  types);
- :mod:`~trackchain.model.contact.forces`: :class:`ContactModel`, every link's contact at
  once (numpy, or the compiled kernel);
- :mod:`~trackchain.model.contact.kernel`: the compiled (numba) contact evaluation and its
  Jacobians;
- :mod:`~trackchain.model.contact.jacobian`: the linearisation of the implicit coupling
  (numpy reference), :mod:`~trackchain.model.contact.linear_kernel` its compiled arithmetic;
- :mod:`~trackchain.model.contact.state_kernel`: the bodies' states from Exudyn's
  coordinates, compiled.

Imports inside go one way: states and laws below, kernel and jacobian on them, forces on
all of them.
"""
