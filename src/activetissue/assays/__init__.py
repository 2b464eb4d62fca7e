"""Assays: droplet preparation, a plain run, tensiometer compression, fusion, the slab tension."""
