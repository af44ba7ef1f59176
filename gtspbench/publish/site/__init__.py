"""``gtspbench site --out DIR``: a static results site built from the stored runs.

No server and no network: every page is plain HTML with its data embedded as JSON, its script
and style (and Plotly's bundle) copied into ``DIR/assets``.  The output is a function of the
runs and the committed figures only (sorted keys, fixed ids, no clock), so two builds of the
same inputs are byte-identical.  Modules: :mod:`.answers` (the home page's numbers),
:mod:`.tours` (per-instance drawings), :mod:`.tables` (studies and claims as tables),
:mod:`.markup` (HTML), :mod:`.provenance`, :mod:`.build` (the pages and their files).
"""
