"""Constitutive closures: small pure functions returning UFL expressions, chosen by name in the case."""
