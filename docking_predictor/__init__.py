"""Docking predictor (seed 001): Elman sensory prediction and CACLA control for NAO docking."""
