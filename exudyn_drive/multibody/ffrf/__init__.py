"""The drive with finite rotations: FFRF flexible bodies spinning at speed (`bodies="ffrf"`), docs/ffrf.md."""
