"""What several test modules share: strategies, files, the command line, references."""
