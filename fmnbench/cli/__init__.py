"""Layer 12, the click CLI: one module per subcommand; parses options, calls the registry or
a layer below, prints.

May import: every layer.
"""
