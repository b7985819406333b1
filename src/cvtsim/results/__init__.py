"""Results: runs and batch summaries, and their exports."""
