"""The Level-0 simulator: flat folded geometry, layer orders, states and folding steps."""
