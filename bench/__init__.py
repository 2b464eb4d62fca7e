"""Benchmarks of activetissue, each a script run from the repository's root as a module:

    python -m bench.engine --sizes 1000 --steps 100

They import only the public names of ``activetissue``; what several of them share is in
``bench._common`` (the cached droplets, the engine's timed rate).
"""
