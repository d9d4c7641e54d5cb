"""trackchain: vibration and dynamic stress of tracked-vehicle track chains.

Sub-packages: ``fe_link`` (finite element model of one track link), ``model`` (the Exudyn
multibody vehicle), ``postproc`` (joint reactions, modal forces, stresses; no Exudyn),
``io`` (files), ``visuals`` (figures).
"""

__version__ = "0.1.0"
