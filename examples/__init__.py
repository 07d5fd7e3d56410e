"""Examples: each script writes its figure and returns its numbers (tests pin them)."""
