"""fold_env: origami folding as a planning and reinforcement-learning problem.

Layers, each importing only those above it:

* :mod:`fold_env.cp` — crease patterns in the FOLD data model (files, planarization,
  canonical form, local checks);
* :mod:`fold_env.render` — pictures.

The Level-0 simulator, the OrigamiCode tasks and the Gymnasium environment build on
these (see the issues in the tracker for their status).
"""

from .cp import CreasePattern, CreasePatternError, load, save

__version__ = "0.1.0"

__all__ = ["CreasePattern", "CreasePatternError", "__version__", "load", "save"]
