"""Studies of a case: runs, sweeps, sea states, the coupling laboratory."""
