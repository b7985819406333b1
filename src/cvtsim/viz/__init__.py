"""Figures: functions that draw results on matplotlib axes and compute nothing."""
