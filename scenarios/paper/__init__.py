"""The paper's curve schemes re-evaluated beside its printed numbers."""
