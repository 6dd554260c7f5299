"""Pure algorithms on numpy arrays. Imports nothing of sim or ui."""
