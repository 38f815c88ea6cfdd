"""The ``brickwork`` command line (one module per subcommand)."""
