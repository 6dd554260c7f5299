"""The viser browser workbench."""
