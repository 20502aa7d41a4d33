"""Arm conditioning (seed 002): HTM online prediction, recall and classical conditioning."""
