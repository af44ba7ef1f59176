"""A run's identity: the key that says which stored runs the current code would reproduce
(:mod:`~gtspbench.identity.run_key`), and re-keying runs stored under older keys
(:mod:`~gtspbench.identity.rekey`).

May import the top-level core modules and :mod:`gtspbench.instances`.  Imports nothing itself.
"""
