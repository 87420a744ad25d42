"""Independent Python implementation of the MRD-AAS plant (shared/spec/plant.md)."""
