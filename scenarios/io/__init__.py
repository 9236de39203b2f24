"""Output files without plotting: checked directories, atomic JSON."""
