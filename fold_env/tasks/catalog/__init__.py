"""One module per OrigamiCode category; each defines ``CATEGORY``."""
