"""firmware_py.model."""
