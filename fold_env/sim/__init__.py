"""The Level-0 simulator: flat folded geometry, layer orders, states and folding steps, and
the flat-foldability check (:mod:`.check`, ``fold_env.check``)."""
