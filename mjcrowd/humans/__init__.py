"""Human motion models."""
