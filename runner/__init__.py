"""KAXAN ROV simulator: FMU build/validation, real-time runner, sweeps (the `kaxan` CLI)."""
