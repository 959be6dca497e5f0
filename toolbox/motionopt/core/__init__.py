"""Plumbing every stage uses: error types, located YAML, resource limits, atomic files, checksums,
the per-user cache, .npz reading, JSON-safe data, the phases of a point run. Imports nothing above it."""
