"""The ground floor: units, errors, input checks, files, threads, roots and result printing.

Imports nothing of the toolkit.
"""
