"""Learned baselines (PPO variants) and the evaluation harness shared with the certified
controller."""
