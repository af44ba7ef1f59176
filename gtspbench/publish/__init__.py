"""What is committed and published: studies, the run export, figures and plots, time to
quality, the rebuild and its manifest, the CI regression and the static site.

May import every other package of gtspbench except :mod:`gtspbench.api` and
:mod:`gtspbench.cli`, which sit on top.  Imports nothing itself.
"""
