"""Flow computations beyond potential flow."""
