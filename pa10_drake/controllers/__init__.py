"""Controllers: one module per controller, all with the same ports (see docs/architecture.md)."""
