"""Layer 0, plain: the types and services every other layer uses, with no Taichi kernel.

Owns input checks (``validate``), memory and size bounds (``limits``), the one lazy
``ti.init`` (``runtime``) and the memos for Taichi's front end (``frontend``), TOML schemas
and the shipped configs (``config``), ``Kind`` and the frozen ``Graph`` (``graph``),
CSR offsets (``csr``), ``SeedSequence`` streams (``seeds``), paired bootstrap verdicts
(``stats``), stacked trial arrays (``trialdata``), point files (``io``), results folders and
provenance (``results``) and where a sweep's trials run (``executors``).

May import: nothing of fmnbench outside ``core``.
"""
