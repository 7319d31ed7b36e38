"""The Exudyn multibody engine: the drive assembled by Exudyn from bodies, connectors and loads."""
