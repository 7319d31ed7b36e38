"""The matrix reference engine: eq. (27)/(38) solved without Exudyn."""
