"""One module per hierarchical method; each exposes a persistent solver class."""
