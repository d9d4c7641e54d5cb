"""The benchmark studies behind ``scripts/bench.py``: one module a study, each a function
returning its JSON-ready section of ``benchmarks/bench.json`` (wall times are measured,
never asserted): ``fe_link``, ``vehicle`` (with the step halving), ``postproc``, ``floor``,
``contact_backends``, ``tolerance``, ``coupling``, ``flexible``; ``common`` what they share.
"""
