"""The application layer: the ``trackchain`` command and the whole jobs behind it.

Imports go one way: ``cli`` (the command) uses ``jobs`` (simulate, post-process, figures,
reproduce), ``report`` (the reproduction report), ``export_vtk`` and ``sweep``; those use
``args`` (the shared argparse helpers) and the library below (params, fe_link, io, postproc,
visuals, model), never ``cli``. Nothing below this package imports it.
"""
