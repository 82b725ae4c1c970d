"""Layer 9, one module per figure or study: compute, then save arrays (NPZ/CSV/JSON) and
provenance; never draws.

May import: every layer below and the public API ``fmnbench``; never ``plots``.
"""
