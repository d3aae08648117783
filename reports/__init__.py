"""Builds the design PDF from toolkit results."""
