"""The duty cycle (docs/duty-cycle.md): a mission of segments over terrains and manoeuvres,
each run in chunks that stream every link's stress into rainflow counts and can resume
(:mod:`.segment`), combined into every link's damage per km and life in km with the
ensemble's spread (:mod:`.mission`) and reported (:mod:`.report`). The file: :mod:`.spec`.
"""
