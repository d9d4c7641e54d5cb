"""trackchain: vibration and dynamic stress of tracked-vehicle track chains.

Modules: ``params`` (the parameter file), ``topology`` (the numbering), ``errors``; sub-packages
``fe_link`` (finite element model of one track link), ``model`` (the Exudyn multibody
vehicle), ``postproc`` (joint reactions, modal forces, stresses, run summary; no Exudyn),
``io`` (the run records and files), ``visuals`` (figures).
"""

__version__ = "0.1.0"
