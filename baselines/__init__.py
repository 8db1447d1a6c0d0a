"""Scripted comparators and the evaluation harness.

Empty for now: the Dubins, PSO, Dubins-CPSO and guidance policies and the Monte Carlo
harness arrive with the baselines issue. The package exists so that the install layout
(three import packages) is fixed from the start.
"""
