"""The analyzers shipped with vvbench, registered through the ``vvbench`` entry-point group."""
