"""The scenario spec: the YAML schema and its sections, loading, and conversion to settings."""
