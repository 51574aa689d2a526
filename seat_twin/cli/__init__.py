"""The ``seat-twin`` command line: thin shells that parse arguments, call the core, print."""
