"""Cross-checks of the engines against each other (Exudyn model against the matrix reference)."""
